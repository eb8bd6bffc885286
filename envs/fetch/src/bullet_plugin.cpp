// hilorl_fetch_bullet.so: the Fetch pick-and-place task on Bullet.
#include "hilorl/cpp/adapters.hpp"
#include "hilorl_fetch/fetch_env.hpp"

namespace {
using Env = hilorl::fetch::FetchEnvOn<&hilorl::fetch::make_bullet_physics>;
const hilorl::sdk::Component kComponents[] = {hilorl::sdk::env_component<Env>(
    "env.fetch_bullet",
    "Fetch pick-and-place (Gymnasium-Robotics semantics) on Bullet: tasks pick_place, "
    "pick_place_corner, pick_lift_place; skills approach, grab, lift, reach.",
    hilorl::fetch::kFetchDefaultsJson, hilorl::fetch::kFetchDocsJson)};
}  // namespace

HLR_SDK_PLUGIN("hilorl-fetch-bullet", "0.1.0", kComponents)

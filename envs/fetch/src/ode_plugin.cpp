// hilorl_fetch_ode.so: the Fetch pick-and-place task on ODE.
#include "hilorl/cpp/adapters.hpp"
#include "hilorl_fetch/fetch_env.hpp"

namespace {
using Env = hilorl::fetch::FetchEnvOn<&hilorl::fetch::make_ode_physics>;
const hilorl::sdk::Component kComponents[] = {hilorl::sdk::env_component<Env>(
    "env.fetch_ode",
    "Fetch pick-and-place (Gymnasium-Robotics semantics) on ODE: tasks pick_place, "
    "pick_place_corner, pick_lift_place; skills approach, grab, lift, reach.",
    hilorl::fetch::kFetchDefaultsJson, hilorl::fetch::kFetchDocsJson)};
}  // namespace

HLR_SDK_PLUGIN("hilorl-fetch-ode", "0.1.0", kComponents)

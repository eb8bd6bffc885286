// env.highway: the thin ABI wrapper around highway::Sim. Parses and validates the JSON config
// (every key is in kKeys, its default highway::Config's), maps errors to ABI status codes.
#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "highway_sim.hpp"
#include "hilorl/cpp/plugin.hpp"

namespace {

using namespace hilorl;
// The default config keeps the keys in kKeys' order.
using json = nlohmann::ordered_json;

const char* const kId = "env.highway";

[[noreturn]] void bad(const std::string& key, const std::string& msg) {
  throw sdk::Error(HLR_ERR_INVALID_ARGUMENT, std::string(kId) + "." + key + ": " + msg);
}

// Reading one config value into a field of highway::Config, by the field's type.
void read_into(const sdk::Config& c, const char* key, double& out) {
  const auto& j = c.at(key);
  if (!j.is_number()) bad(key, "must be a number, got " + std::string(j.type_name()));
  out = j.get<double>();
}
void read_into(const sdk::Config& c, const char* key, int32_t& out) {
  const auto& j = c.at(key);
  if (!j.is_number_integer() && !(j.is_number_float() && std::floor(j.get<double>()) == j.get<double>()))
    bad(key, "must be an integer, got " + j.dump());
  const double d = j.get<double>();
  if (d < -2147483648.0 || d > 2147483647.0) bad(key, "out of range");
  out = static_cast<int32_t>(d);
}
void read_into(const sdk::Config& c, const char* key, bool& out) {
  const auto& j = c.at(key);
  if (!j.is_boolean()) bad(key, "must be true or false, got " + j.dump());
  out = j.get<bool>();
}
void read_into(const sdk::Config& c, const char* key, double (&out)[2]) {
  const auto& j = c.at(key);
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number())
    bad(key, "must be an array of two numbers [low, high]");
  out[0] = j[0].get<double>();
  out[1] = j[1].get<double>();
}

// The names of the choice keys' values.
template <class E>
using Names = std::initializer_list<std::pair<const char*, E>>;
const Names<highway::Scenario>& names_of(highway::Scenario) {
  static const Names<highway::Scenario> n = {{"highway", highway::Scenario::Highway}, {"overtake", highway::Scenario::Overtake}};
  return n;
}
const Names<highway::ObsKind>& names_of(highway::ObsKind) {
  static const Names<highway::ObsKind> n = {{"relational", highway::ObsKind::Relational}, {"kinematics", highway::ObsKind::Kinematics}};
  return n;
}
const Names<highway::SteeringMode>& names_of(highway::SteeringMode) {
  static const Names<highway::SteeringMode> n = {{"angle", highway::SteeringMode::Angle},
                                                 {"lateral_speed", highway::SteeringMode::LateralSpeed}};
  return n;
}
const Names<highway::Culling>& names_of(highway::Culling) {
  static const Names<highway::Culling> n = {
      {"sweep", highway::Culling::Sweep}, {"fcl_broadphase", highway::Culling::FclBroadphase}, {"all_pairs", highway::Culling::AllPairs}};
  return n;
}
const Names<highway::Compat>& names_of(highway::Compat) {
  static const Names<highway::Compat> n = {{"none", highway::Compat::None}, {"highway-env", highway::Compat::HighwayEnv}};
  return n;
}
template <class E>
  requires std::is_enum_v<E>
void read_into(const sdk::Config& c, const char* key, E& out) {
  out = c.choice<E>(key, names_of(E{}));
}

// A field's value as the plugin's default config shows it.
json default_json(double v) { return v; }
json default_json(int32_t v) { return v; }
json default_json(bool v) { return v; }
json default_json(const double (&v)[2]) { return json::array({v[0], v[1]}); }
template <class E>
  requires std::is_enum_v<E>
json default_json(E v) {
  for (const auto& [name, value] : names_of(v))
    if (value == v) return name;
  throw std::logic_error("a default without a name");
}

// One config key: how it is read into highway::Config and how its default is written out.
struct Key {
  const char* name;
  void (*read)(const sdk::Config&, const char* key, highway::Config&);
  json (*default_value)(const highway::Config&);
  const char* meaning;  // one line for `hilorl describe`
};

template <auto Field>
constexpr Key key(const char* name, const char* meaning) {
  return {name, [](const sdk::Config& c, const char* k, highway::Config& h) { read_into(c, k, h.*Field); },
          [](const highway::Config& h) { return default_json(h.*Field); }, meaning};
}
// Every field of highway::Config is the config key of the same name.
#define HIGHWAY_KEY(field, meaning) key<&highway::Config::field>(#field, meaning)

// initial_lane_id: null (a random lane, -1 in highway::Config) or a lane index.
void read_initial_lane(const sdk::Config& c, const char* key, highway::Config& h) {
  h.initial_lane_id = -1;
  if (c.at(key).is_null()) return;
  read_into(c, key, h.initial_lane_id);
  if (h.initial_lane_id < 0) bad(key, "must be null or >= 0");
}
json default_initial_lane(const highway::Config& h) { return h.initial_lane_id < 0 ? json() : json(h.initial_lane_id); }

// Every key, in the order they are read (the first bad one is the error). The defaults are
// highway::Config's: highway-env's values (HighwayEnv 1.12, highway-v0) except where README.md
// says why.
const Key kKeys[] = {
    HIGHWAY_KEY(scenario, "\"highway\" (traffic on a multi-lane road) or \"overtake\" (pass one slow car)"),
    HIGHWAY_KEY(observation, "\"relational\" (the paper's R^25 plus tail: the ego and its four neighbours relative to it) or \"kinematics\" (highway-env's)"),
    HIGHWAY_KEY(lanes_count, "number of lanes, 1..30"),
    HIGHWAY_KEY(vehicles_count, "other cars (highway scenario)"),
    HIGHWAY_KEY(vehicles_density, "traffic density: the gaps between spawned cars scale with 1 / density"),
    HIGHWAY_KEY(simulation_frequency, "simulation steps per second (Hz)"),
    HIGHWAY_KEY(policy_frequency, "decisions per second (Hz), at most the simulation frequency"),
    HIGHWAY_KEY(duration, "episode length in seconds: max_episode_steps = duration x policy_frequency"),
    HIGHWAY_KEY(ego_spacing, "the spacing of the ego's spawn among the traffic"),
    {"initial_lane_id", &read_initial_lane, &default_initial_lane, "the ego's start lane (0 = leftmost); null = a random lane"},
    HIGHWAY_KEY(ego_initial_speed, "the ego's start speed, m/s"),
    HIGHWAY_KEY(collision_reward, "reward weight of a crash"),
    HIGHWAY_KEY(right_lane_reward, "reward weight of driving in the rightmost lane"),
    HIGHWAY_KEY(high_speed_reward, "reward weight of the forward speed within reward_speed_range"),
    HIGHWAY_KEY(reward_speed_range, "[low, high] m/s: the forward speed mapped to [0, 1] for the speed reward"),
    HIGHWAY_KEY(normalize_reward, "map the reward to [0, 1]"),
    HIGHWAY_KEY(offroad_terminal, "leaving the road ends the episode (counted as crashed)"),
    HIGHWAY_KEY(other_vehicles_check_collisions, "false: only pairs with the ego collide (highway-fast)"),
    HIGHWAY_KEY(acceleration_range, "[low, high] m/s^2 for action[0] = -1 .. 1"),
    HIGHWAY_KEY(steering_range, "[low, high] rad for action[1] = -1 .. 1 (angle mode); the steering limit in lateral_speed mode"),
    HIGHWAY_KEY(steering_mode, "\"angle\" (highway-env) or \"lateral_speed\" (action[1] commands a lateral speed; the hilorl preset)"),
    HIGHWAY_KEY(lateral_speed_max, "m/s for action[1] = +-1 in lateral_speed mode"),
    HIGHWAY_KEY(ego_speed_range, "[low, high] m/s: the ego's speed is kept within it"),
    HIGHWAY_KEY(lane_width, "m"),
    HIGHWAY_KEY(road_length, "m"),
    HIGHWAY_KEY(speed_limit, "m/s: the traffic's target speeds stay at or below it"),
    HIGHWAY_KEY(perception_distance, "m: cars further away are not observed"),
    HIGHWAY_KEY(merge_safe_braking, "m/s^2: a merge may start (its initiation set) when neither the new follower nor the ego would brake harder than this"),
    HIGHWAY_KEY(accelerate_headway, "s: the time gap at which accelerate's goal follows a car ahead, and below which its time-gap penalty starts"),
    HIGHWAY_KEY(accelerate_holds_lane, "true: accelerate's lane error is measured to the lane its episode started in"),
    HIGHWAY_KEY(accelerate_crash_reward, "accelerate's skill reward on a crash (the other skills': -3)"),
    HIGHWAY_KEY(overtake_distance_range, "[low, high] m: the slow car's start distance ahead (overtake scenario)"),
    HIGHWAY_KEY(overtake_speed_range, "[low, high] m/s: the slow car's speed (overtake scenario)"),
    HIGHWAY_KEY(success_reward, "added on the step that succeeds (overtake)"),
    HIGHWAY_KEY(terminate_on_success, "an overtake success ends the episode"),
    HIGHWAY_KEY(collision_culling, "\"sweep\", \"fcl_broadphase\" or \"all_pairs\": which pairs are tested; the same results at different speeds"),
    HIGHWAY_KEY(compat, "\"highway-env\": highway-env 1.12's behaviour wherever this simulation differs (needs steering_mode \"angle\"); \"none\""),
};
#undef HIGHWAY_KEY

// What each key means, for `hilorl describe`.
const char* docs_json() {
  static const std::string text = [] {
    json j = json::object();
    for (const Key& k : kKeys) j[k.name] = k.meaning;
    return j.dump();
  }();
  return text.c_str();
}

// The component's default config: every key with highway::Config's default.
const char* defaults_json() {
  static const std::string text = [] {
    const highway::Config d;
    json j = json::object();
    for (const Key& k : kKeys) j[k.name] = k.default_value(d);
    return j.dump(2);
  }();
  return text.c_str();
}

highway::Config parse(const sdk::Config& c) {
  highway::Config h;
  for (const Key& k : kKeys) k.read(c, k.name, h);
  try {
    h.validate();
  } catch (const highway::ConfigError& e) {
    bad(e.key, std::string(e.what()).substr(e.key.size() + 2));
  }
  return h;
}

class HighwayEnv : public sdk::Env {
 public:
  HighwayEnv(const sdk::Config& c, sdk::Host) : sim_(parse(c)) {}

  sdk::EnvSpec spec() const override {
    sdk::EnvSpec s;
    std::vector<double> lo, hi;
    sim_.feature_bounds(lo, hi);
    s.observation = sdk::Box(lo, hi, sim_.feature_names());
    s.observation.docs = sim_.feature_docs();
    s.action = sdk::Box({-1, -1}, {1, 1}, {"acceleration", "steering"});
    s.action.docs = {"acceleration: -1 .. 1 maps to acceleration_range",
                     "steering: -1 .. 1 maps to steering_range (angle mode) or to +-lateral_speed_max (lateral_speed mode)"};
    s.max_episode_steps = sim_.config().max_episode_steps();
    s.can_save = s.can_render = s.initiation = true;
    for (uint32_t m = 0; m < highway::kMetricCount; ++m) s.metric_names.emplace_back(highway::metric_name(m));
    for (uint32_t k = 0; k < skill_count(); ++k)
      s.skills.push_back({highway::skill_name(k), highway::skill_description(k)});
    s.predicate_hints = {{"predicates.interval", sim_.default_predicates_json()}};
    s.success_metric = "success";
    return s;
  }
  void reset(uint64_t seed, double* obs) override {
    sim_.reset(seed);
    sim_.observe(obs);
  }
  sdk::StepResult step(const double* a, double* obs) override {
    const highway::StepOut o = sim_.step(a[0], a[1]);
    sim_.observe(obs);
    sdk::StepResult r;
    r.reward = o.reward;
    r.terminated = o.terminated;
    return r;
  }
  void metrics(double* out) const override { sim_.metrics(out); }
  void skill_reset(uint32_t skill, uint64_t seed, double* obs) override {
    try {
      sim_.skill_reset(skill, seed);
    } catch (const std::logic_error& e) {
      throw sdk::Error(HLR_ERR_INVALID_ARGUMENT, std::string(kId) + ": " + e.what());
    }
    sim_.observe(obs);
  }
  void skill_status(uint32_t skill, double* reward, uint32_t* done) const override {
    bool d = false;
    sim_.skill_status(skill, reward, &d);
    *done = d ? 1u : 0u;
  }
  void skill_available(bool* out) const override {
    for (uint32_t k = 0; k < skill_count(); ++k) out[k] = sim_.skill_available(k);
  }
  std::vector<uint8_t> save_state() const override { return sim_.save(); }
  void restore_state(const uint8_t* data, uint64_t size) override {
    try {
      sim_.restore(data, static_cast<size_t>(size));
    } catch (const std::runtime_error& e) {
      throw sdk::Error(HLR_ERR_CORRUPT, std::string(kId) + ": " + e.what());
    }
  }
  std::string render_svg() const override { return sim_.render_svg(); }

 private:
  uint32_t skill_count() const { return sim_.config().lanes_count >= 2 ? highway::kSkillCount : 2; }  // no merges on one lane
  highway::Sim sim_;
};

const hilorl::sdk::Component kComponents[] = {sdk::env_component<HighwayEnv>(
    kId, "Highway driving among IDM / MOBIL traffic with a continuous kinematic-bicycle ego (HiLoRL section 4.1).",
    defaults_json(), docs_json())};

}  // namespace

HLR_SDK_PLUGIN("hilorl-highway", "0.1.0", kComponents)

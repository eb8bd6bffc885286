// env.highway: the thin ABI wrapper around highway::Sim. Parses and validates the JSON config
// (every key is in kDefaults with its default), maps errors to ABI status codes.
#include <cmath>
#include <string>
#include <vector>

#include "highway_sim.hpp"
#include "hilorl/cpp/plugin.hpp"

namespace {

using namespace hilorl;

// Defaults: highway-env's values (HighwayEnv 1.12, highway-v0) except where README.md says why.
const char* const kDefaults = R"({
  "scenario": "highway",
  "observation": "relational",
  "lanes_count": 4,
  "vehicles_count": 50,
  "vehicles_density": 1.0,
  "simulation_frequency": 15,
  "policy_frequency": 5,
  "duration": 20,
  "ego_spacing": 2,
  "initial_lane_id": null,
  "ego_initial_speed": 25,
  "collision_reward": -1,
  "right_lane_reward": 0.1,
  "high_speed_reward": 0.4,
  "reward_speed_range": [20, 30],
  "normalize_reward": true,
  "offroad_terminal": true,
  "other_vehicles_check_collisions": true,
  "acceleration_range": [-5, 5],
  "steering_range": [-0.7853981633974483, 0.7853981633974483],
  "steering_mode": "angle",
  "lateral_speed_max": 4,
  "ego_speed_range": [0, 40],
  "lane_width": 4,
  "road_length": 10000,
  "speed_limit": 30,
  "perception_distance": 200,
  "merge_safe_braking": 2,
  "accelerate_headway": 1.5,
  "accelerate_holds_lane": false,
  "accelerate_crash_reward": -10,
  "overtake_distance_range": [30, 50],
  "overtake_speed_range": [15, 20],
  "success_reward": 1.0,
  "terminate_on_success": true,
  "collision_culling": "sweep"
})";

const char* const kId = "env.highway";

[[noreturn]] void bad(const std::string& key, const std::string& msg) {
  throw sdk::Error(HLR_ERR_INVALID_ARGUMENT, std::string(kId) + "." + key + ": " + msg);
}

void range2(const sdk::Config& c, const char* key, double out[2]) {
  const auto& j = c.at(key);
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number())
    bad(key, "must be an array of two numbers [low, high]");
  out[0] = j[0].get<double>();
  out[1] = j[1].get<double>();
}

double number(const sdk::Config& c, const char* key) {
  const auto& j = c.at(key);
  if (!j.is_number()) bad(key, "must be a number, got " + std::string(j.type_name()));
  return j.get<double>();
}

int32_t integer(const sdk::Config& c, const char* key) {
  const auto& j = c.at(key);
  if (!j.is_number_integer() && !(j.is_number_float() && std::floor(j.get<double>()) == j.get<double>()))
    bad(key, "must be an integer, got " + j.dump());
  const double d = j.get<double>();
  if (d < -2147483648.0 || d > 2147483647.0) bad(key, "out of range");
  return static_cast<int32_t>(d);
}

bool boolean(const sdk::Config& c, const char* key) {
  const auto& j = c.at(key);
  if (!j.is_boolean()) bad(key, "must be true or false, got " + j.dump());
  return j.get<bool>();
}

highway::Config parse(const sdk::Config& c) {
  highway::Config h;
  using highway::Scenario, highway::ObsKind, highway::SteeringMode, highway::Culling;
  h.scenario = c.choice<Scenario>("scenario", {{"highway", Scenario::Highway}, {"overtake", Scenario::Overtake}});
  h.observation = c.choice<ObsKind>("observation", {{"relational", ObsKind::Relational}, {"kinematics", ObsKind::Kinematics}});
  h.lanes_count = integer(c, "lanes_count");
  h.vehicles_count = integer(c, "vehicles_count");
  h.vehicles_density = number(c, "vehicles_density");
  h.simulation_frequency = number(c, "simulation_frequency");
  h.policy_frequency = number(c, "policy_frequency");
  h.duration = number(c, "duration");
  h.ego_spacing = number(c, "ego_spacing");
  h.initial_lane_id = c.at("initial_lane_id").is_null() ? -1 : integer(c, "initial_lane_id");
  if (!c.at("initial_lane_id").is_null() && h.initial_lane_id < 0) bad("initial_lane_id", "must be null or >= 0");
  h.ego_initial_speed = number(c, "ego_initial_speed");
  h.collision_reward = number(c, "collision_reward");
  h.right_lane_reward = number(c, "right_lane_reward");
  h.high_speed_reward = number(c, "high_speed_reward");
  range2(c, "reward_speed_range", h.reward_speed_range);
  h.normalize_reward = boolean(c, "normalize_reward");
  h.offroad_terminal = boolean(c, "offroad_terminal");
  h.other_vehicles_check_collisions = boolean(c, "other_vehicles_check_collisions");
  range2(c, "acceleration_range", h.acceleration_range);
  range2(c, "steering_range", h.steering_range);
  h.steering_mode =
      c.choice<SteeringMode>("steering_mode", {{"angle", SteeringMode::Angle}, {"lateral_speed", SteeringMode::LateralSpeed}});
  h.lateral_speed_max = number(c, "lateral_speed_max");
  range2(c, "ego_speed_range", h.ego_speed_range);
  h.lane_width = number(c, "lane_width");
  h.road_length = number(c, "road_length");
  h.speed_limit = number(c, "speed_limit");
  h.perception_distance = number(c, "perception_distance");
  h.merge_safe_braking = number(c, "merge_safe_braking");
  h.accelerate_headway = number(c, "accelerate_headway");
  h.accelerate_holds_lane = boolean(c, "accelerate_holds_lane");
  h.accelerate_crash_reward = number(c, "accelerate_crash_reward");
  range2(c, "overtake_distance_range", h.overtake_distance_range);
  range2(c, "overtake_speed_range", h.overtake_speed_range);
  h.success_reward = number(c, "success_reward");
  h.terminate_on_success = boolean(c, "terminate_on_success");
  h.collision_culling = c.choice<Culling>(
      "collision_culling",
      {{"sweep", Culling::Sweep}, {"fcl_broadphase", Culling::FclBroadphase}, {"all_pairs", Culling::AllPairs}});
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
    s.action = sdk::Box({-1, -1}, {1, 1}, {"acceleration", "steering"});
    s.max_episode_steps = sim_.config().max_episode_steps();
    s.flags = HLR_ENV_CAN_SAVE | HLR_ENV_CAN_RENDER | HLR_ENV_HAS_INITIATION;
    for (uint32_t m = 0; m < highway::kMetricCount; ++m) s.metric_names.emplace_back(highway::metric_name(m));
    for (uint32_t k = 0; k < skill_count(); ++k)
      s.skills.push_back({highway::skill_name(k), highway::skill_description(k)});
    s.default_predicates_json = sim_.default_predicates_json();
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

const hlr_component kComponents[] = {sdk::env_component<HighwayEnv>(
    kId, "Highway driving among IDM / MOBIL traffic with a continuous kinematic-bicycle ego (HiLoRL section 4.1).",
    kDefaults)};

}  // namespace

HLR_SDK_PLUGIN("hilorl-highway", "0.1.0", kComponents)

// The highway simulation: a straight multi-lane road, IDM / MOBIL traffic, a kinematic-bicycle
// ego with continuous [acceleration, steering] actions, after highway-env (HighwayEnv 1.12).
// A plain C++ library: no ABI types here; the plugin (plugin.cpp) is a thin wrapper.
#pragma once
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "collision.hpp"
#include "rng.hpp"
#include "vehicle.hpp"

namespace highway {

enum class Scenario : uint32_t { Highway = 0, Overtake = 1 };
enum class ObsKind : uint32_t { Relational = 0, Kinematics = 1 };
// How action[1] drives the ego: a steering angle (highway-env), or a lateral-speed command that
// the ego's own heading controller (the IDM cars' one) turns into steering.
enum class SteeringMode : uint32_t { Angle = 0, LateralSpeed = 1 };
// Which behaviour the documented differences from highway-env take: ours (README.md) or
// highway-env 1.12's own, so that its published numbers can be reproduced here.
enum class Compat : uint32_t { None = 0, HighwayEnv = 1 };

// A bad configuration value; `key` names the config key.
struct ConfigError : std::invalid_argument {
  std::string key;
  ConfigError(std::string k, const std::string& msg) : std::invalid_argument(k + ": " + msg), key(std::move(k)) {}
};

// Every field is a config key of the plugin (same name); see README.md for the defaults' why.
struct Config {
  Scenario scenario = Scenario::Highway;
  ObsKind observation = ObsKind::Relational;
  int32_t lanes_count = 4;
  int32_t vehicles_count = 50;
  double vehicles_density = 1.0;
  double simulation_frequency = 15;  // Hz
  double policy_frequency = 5;       // Hz
  double duration = 20;              // s; max_episode_steps = duration * policy_frequency
  double ego_spacing = 2;
  int32_t initial_lane_id = -1;      // -1 = random
  double ego_initial_speed = 25;
  double collision_reward = -1;
  double right_lane_reward = 0.1;
  double high_speed_reward = 0.4;
  double reward_speed_range[2] = {20, 30};
  bool normalize_reward = true;
  bool offroad_terminal = true;
  bool other_vehicles_check_collisions = true;
  double acceleration_range[2] = {-5, 5};
  double steering_range[2] = {-0.7853981633974483, 0.7853981633974483};
  SteeringMode steering_mode = SteeringMode::Angle;
  double lateral_speed_max = 4;  // m/s for action[1] = +-1 in lateral_speed mode
  double ego_speed_range[2] = {0, 40};  // the ego does not reverse on a highway
  double lane_width = 4;
  double road_length = 10000;
  double speed_limit = 30;
  double perception_distance = 200;
  double merge_safe_braking = 2;  // m/s^2: a merge may start when nobody brakes harder (MOBIL's 2)
  double accelerate_headway = 1.5;   // s: the time gap accelerate's goal follows a car ahead at
  bool accelerate_holds_lane = false;  // accelerate's lane error is to its start lane, not the nearest
  double accelerate_crash_reward = -10;  // accelerate's skill reward on a crash (the other skills': -3)
  // overtake scenario
  double overtake_distance_range[2] = {30, 50};  // initial gap to the slow car, m (centre to centre)
  double overtake_speed_range[2] = {15, 20};     // the slow car's speed, m/s
  double success_reward = 1.0;                   // added on the step that succeeds (overtake)
  bool terminate_on_success = true;
  Culling collision_culling = Culling::Sweep;
  Compat compat = Compat::None;

  bool highway_env_compat() const { return compat == Compat::HighwayEnv; }
  void validate() const;  // throws ConfigError naming the key
  uint32_t max_episode_steps() const;
  int32_t frames_per_step() const;
};

// Observation layout (relational): ego, ahead, behind, left, right (present, x, y, vx, vy) and
// the tail features below. x is in vehicle lengths (5 m) relative to the ego; y in metres in the
// road frame (lane i centred at i * lane_width); velocities in m/s.
inline constexpr uint32_t kObsDim = 31;
inline constexpr double kXUnit = 5.0;
namespace obs {
inline constexpr uint32_t kEgo = 0, kAhead = 5, kBehind = 10, kLeft = 15, kRight = 20;
inline constexpr uint32_t kL0 = 25, kL1 = 26, kHeading = 27, kLaneOffset = 28, kLeftLane = 29, kRightLane = 30;
}  // namespace obs

inline constexpr uint32_t kSkillCount = 4;
enum Skill : uint32_t { kAccelerate = 0, kDecelerate = 1, kMergeLeft = 2, kMergeRight = 3 };
const char* skill_name(uint32_t s);
const char* skill_description(uint32_t s);

inline constexpr uint32_t kMetricCount = 7;
const char* metric_name(uint32_t m);  // crashed, speed, forward_speed, lane, target_lane, success, distance

struct StepOut {
  double reward = 0;
  bool terminated = false;
};

// Where the time goes (filled when profiling is on).
struct Profile {
  double act_s = 0, step_s = 0, sort_s = 0, collide_s = 0, mobil_s = 0;
  uint64_t frames = 0, mobil_calls = 0, candidate_pairs = 0, swept_hits = 0, fcl_calls = 0;
};

struct RoadGeometry;  // kinematics.hpp

class Sim {
 public:
  explicit Sim(const Config& cfg);
  ~Sim();
  Sim(const Sim&) = delete;
  Sim& operator=(const Sim&) = delete;

  const Config& config() const { return cfg_; }
  void reset(uint64_t seed);
  void skill_reset(uint32_t skill, uint64_t seed);
  // One policy step; actions in [-1, 1] (the caller clips).
  StepOut step(double accel_action, double steer_action);
  void observe(double* out) const;  // kObsDim values
  void metrics(double* out) const;  // kMetricCount values
  void skill_status(uint32_t skill, double* reward, bool* done) const;
  // The skill's initiation set: may it start now? The lane keepers always; a merge when its lane
  // exists and entering it is safe by MOBIL's criterion (neither the new follower nor the ego
  // brakes harder than the traffic's lane changes allow).
  bool skill_available(uint32_t skill) const;
  std::vector<std::string> feature_names() const;
  std::vector<std::string> feature_docs() const;  // one line per feature, for people
  void feature_bounds(std::vector<double>& low, std::vector<double>& high) const;
  std::string default_predicates_json() const;

  std::vector<uint8_t> save() const;
  void restore(const uint8_t* data, size_t size);  // throws std::runtime_error on a bad blob
  std::string render_svg() const;

  // ---- lower level, used by the tests and the benchmark
  std::vector<Vehicle>& vehicles() { return v_; }
  const std::vector<Vehicle>& vehicles() const { return v_; }
  const Vehicle& ego() const { return v_[0]; }
  void refresh();  // recompute lanes, masks, heading cos / sin and the x order after editing vehicles()
  void frame();    // one simulation frame: every car decides, every car moves, collisions
  void set_ego_action(double acc, double steering_angle);
  // Start an episode from these cars (the ego first, as reset() spawns them) instead of spawning:
  // replays a recorded scene. Throws std::invalid_argument on a scene without exactly one ego.
  void load_scene(const std::vector<Vehicle>& cars);
  int32_t closest_lane(double y) const;
  uint32_t lane_mask(double y) const;
  // highway-env's IDMVehicle.acceleration(ego_vehicle=ego, front_vehicle=front) with the IDM
  // exponent of `self`; -1 means "no vehicle".
  double idm_acceleration(int32_t self, int32_t ego, int32_t front) const;
  double desired_gap(int32_t ego, int32_t front) const;
  bool mobil(int32_t i, int32_t lane) const;
  void change_lane_policy(int32_t i);  // MOBIL's decision for car i (sets its target lane)
  double idm_command(int32_t i) const;  // car i's IDM acceleration over its lane and target lane, clipped
  // Nearest car ahead (s >= own s) and behind (s < own s) among the cars in `lane`.
  std::pair<int32_t, int32_t> neighbours(int32_t i, int32_t lane) const;
  double idm_steering_tan(int32_t i, int32_t lane) const;  // tan of the controller's steering
  double ego_lateral_steering_tan() const;  // lateral_speed mode: steering for the held command
  bool ego_on_road() const;
  double skill_goal_speed(uint32_t skill) const;  // m/s: the speed term's goal of a skill now
  double accelerate_goal(int32_t front) const;     // m/s: accelerate's goal behind car `front` (-1: none)
  bool episode_crashed() const { return crashed_; }
  uint32_t steps() const { return steps_; }
  void set_profiling(bool on) { profiling_ = on; }
  const Profile& profile() const { return prof_; }
  uint32_t start_lane() const { return static_cast<uint32_t>(start_lane_); }
  int32_t overtake_car() const { return overtake_car_; }

 private:
  void spawn_highway();
  void spawn_overtake();
  Vehicle make_ego(int32_t lane, double x, double speed) const;
  Vehicle make_idm(int32_t lane, double x, double speed);
  double spawn_offset(double speed, double spacing) const;
  void begin_episode();
  void idm_act(int32_t i);
  void collide_highway_env();
  RoadGeometry geometry() const;  // the configuration as the kinematics stage sees it
  void collide();
  void sort_order();
  void finish_step(StepOut& out);
  double lane_y(int32_t lane) const { return lane * cfg_.lane_width; }
  int32_t front_in(int32_t i, int32_t lane) const;
  int32_t rear_in(int32_t i, int32_t lane) const;
  // The nearest car ahead of / behind car i that counts in any of `lanes` (a bit mask). For the
  // ego, its own lane_mask: a car straddling two lanes has the cars of both in front of it.
  int32_t front_among(int32_t i, uint32_t lanes) const;
  int32_t rear_among(int32_t i, uint32_t lanes) const;
  void relational(double* out) const;
  void kinematics(double* out) const;
  void tail(double* out) const;
  void clear_around(int32_t lane, double x_from, double x_to);

  Config cfg_;
  double dt_;
  int32_t frames_;
  Rng rng_;
  std::vector<Vehicle> v_;
  std::vector<int32_t> order_, rank_;
  std::vector<std::pair<int32_t, int32_t>> pairs_;
  Culler culler_;
  FclNarrowphase narrow_;
  // episode
  double time_ = 0;
  uint32_t steps_ = 0;
  bool crashed_ = false, offroad_ = false, success_ = false, passed_ = false;
  double sum_speed_ = 0, sum_forward_ = 0, x_start_ = 0;
  int32_t start_lane_ = 0;   // l1: the target lane (the lane the episode started in)
  int32_t overtake_car_ = -1;
  int32_t skill_lane_[kSkillCount] = {0, 0, 0, 0};
  double skill_speed_[kSkillCount] = {0, 0, 0, 0};
  double ego_lateral_command_ = 0;  // m/s, lateral_speed mode (held for the policy step)
  bool profiling_ = false;
  Profile prof_;
};

}  // namespace highway

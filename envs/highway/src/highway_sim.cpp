// Traffic, ego and episode logic of the highway task. The per-frame order is highway-env's:
// every vehicle decides (road.act), every vehicle moves by dt = 1 / simulation_frequency
// (road.step), then collisions are checked; a policy step runs sim / policy frequency frames.
#include "highway_sim.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "kinematics.hpp"

namespace highway {

namespace {

constexpr double kPi = 3.14159265358979323846;

double not_zero(double x) {
  constexpr double eps = 1e-2;
  if (std::abs(x) > eps) return x;
  return x >= 0 ? eps : -eps;
}

double wrap_to_pi(double x) {
  if (x >= -kPi && x < kPi) return x;  // the usual case, and the same value as below
  return x - 2 * kPi * std::floor((x + kPi) / (2 * kPi));
}

// highway-env's ((x + pi) % 2 pi) - pi with Python's float modulo, rounding included.
double wrap_to_pi_python(double x) {
  double m = std::fmod(x + kPi, 2 * kPi);
  if (m < 0) m += 2 * kPi;
  return m - kPi;
}

double clampd(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

void need_finite(const char* key, double x) {
  if (!std::isfinite(x)) throw ConfigError(key, "must be a finite number");
}

void need_range(const char* key, const double r[2], bool strict = true) {
  need_finite(key, r[0]);
  need_finite(key, r[1]);
  if (strict ? !(r[0] < r[1]) : !(r[0] <= r[1]))
    throw ConfigError(key, "must be [low, high] with low " + std::string(strict ? "<" : "<=") + " high");
}

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

HILORL_CPU_TABLES(Kernels, kTables);

const Kernels* kernels_for(hilorl::cpu::Target t) { return kTables.get(t); }
const Kernels& kernels() {
  static const Kernels& k = kTables.selected();
  return k;
}

// ------------------------------------------------------------------ config

void Config::validate() const {
  if (lanes_count < 1 || lanes_count > 30) throw ConfigError("lanes_count", "must be in [1, 30]");
  if (vehicles_count < 0 || vehicles_count > 10000) throw ConfigError("vehicles_count", "must be in [0, 10000]");
  need_finite("vehicles_density", vehicles_density);
  if (!(vehicles_density > 0)) throw ConfigError("vehicles_density", "must be > 0");
  need_finite("simulation_frequency", simulation_frequency);
  if (!(simulation_frequency > 0)) throw ConfigError("simulation_frequency", "must be > 0");
  need_finite("policy_frequency", policy_frequency);
  if (!(policy_frequency > 0)) throw ConfigError("policy_frequency", "must be > 0");
  if (policy_frequency > simulation_frequency)
    throw ConfigError("policy_frequency", "must not exceed simulation_frequency");
  need_finite("duration", duration);
  if (!(duration > 0)) throw ConfigError("duration", "must be > 0");
  if (max_episode_steps() < 1) throw ConfigError("duration", "duration * policy_frequency must be >= 1 step");
  need_finite("ego_spacing", ego_spacing);
  if (!(ego_spacing > 0)) throw ConfigError("ego_spacing", "must be > 0");
  if (initial_lane_id < -1 || initial_lane_id >= lanes_count)
    throw ConfigError("initial_lane_id", "must be null or a lane index in [0, lanes_count)");
  need_finite("collision_reward", collision_reward);
  need_finite("right_lane_reward", right_lane_reward);
  need_finite("high_speed_reward", high_speed_reward);
  if (normalize_reward && !(high_speed_reward + right_lane_reward != collision_reward))
    throw ConfigError("collision_reward", "must differ from high_speed_reward + right_lane_reward to normalise");
  need_range("reward_speed_range", reward_speed_range);
  need_range("acceleration_range", acceleration_range);
  need_range("steering_range", steering_range);
  if (steering_range[0] <= -kPi / 2 || steering_range[1] >= kPi / 2)
    throw ConfigError("steering_range", "must lie within (-pi/2, pi/2)");
  need_finite("lateral_speed_max", lateral_speed_max);
  if (!(lateral_speed_max > 0)) throw ConfigError("lateral_speed_max", "must be > 0");
  need_range("ego_speed_range", ego_speed_range);
  if (ego_speed_range[0] < k::kMinSpeed || ego_speed_range[1] > k::kMaxSpeed)
    throw ConfigError("ego_speed_range", "must lie within [-40, 40]");
  need_finite("ego_initial_speed", ego_initial_speed);
  if (ego_initial_speed < ego_speed_range[0] || ego_initial_speed > ego_speed_range[1])
    throw ConfigError("ego_initial_speed", "must lie within ego_speed_range");
  need_finite("lane_width", lane_width);
  if (!(lane_width >= 2.5)) throw ConfigError("lane_width", "must be >= 2.5 m (a car is 2 m wide)");
  need_finite("road_length", road_length);
  if (!(road_length > 0)) throw ConfigError("road_length", "must be > 0");
  need_finite("speed_limit", speed_limit);
  if (!(speed_limit > 0)) throw ConfigError("speed_limit", "must be > 0");
  need_finite("perception_distance", perception_distance);
  if (!(perception_distance > 0)) throw ConfigError("perception_distance", "must be > 0");
  need_finite("merge_safe_braking", merge_safe_braking);
  if (!(merge_safe_braking > 0)) throw ConfigError("merge_safe_braking", "must be > 0");
  need_finite("accelerate_headway", accelerate_headway);
  if (!(accelerate_headway > 0 && accelerate_headway <= 5)) throw ConfigError("accelerate_headway", "must be in (0, 5] s");
  need_finite("accelerate_crash_reward", accelerate_crash_reward);
  need_range("overtake_distance_range", overtake_distance_range, false);
  if (overtake_distance_range[0] <= k::kLength)
    throw ConfigError("overtake_distance_range", "must start beyond a car length (5 m)");
  need_range("overtake_speed_range", overtake_speed_range, false);
  if (overtake_speed_range[0] < 0) throw ConfigError("overtake_speed_range", "must be >= 0");
  need_finite("success_reward", success_reward);
  if (highway_env_compat() && steering_mode != SteeringMode::Angle)
    throw ConfigError("steering_mode", "must be \"angle\" with compat \"highway-env\" (highway-env steers by angle)");
  if (scenario == Scenario::Overtake && lanes_count < 2)
    throw ConfigError("lanes_count", "the overtake scenario needs at least 2 lanes");
}

uint32_t Config::max_episode_steps() const {
  return static_cast<uint32_t>(std::llround(duration * policy_frequency));
}

int32_t Config::frames_per_step() const {
  // highway-env: int(simulation_frequency // policy_frequency)
  return std::max<int32_t>(1, static_cast<int32_t>(std::floor(simulation_frequency / policy_frequency + 1e-9)));
}

const char* skill_name(uint32_t s) {
  static const char* names[kSkillCount] = {"accelerate", "decelerate", "merge_left", "merge_right"};
  return s < kSkillCount ? names[s] : "";
}

const char* skill_description(uint32_t s) {
  static const char* d[kSkillCount] = {
      "Keep the lane centre and speed up to the top of the reward speed range (30 m/s).",
      "Keep the lane centre and slow to 20 m/s, or to 2 m/s below a slower car ahead within 60 m.",
      "Change to the lane on the left and settle on its centre, holding the speed.",
      "Change to the lane on the right and settle on its centre, holding the speed."};
  return s < kSkillCount ? d[s] : "";
}

const char* metric_name(uint32_t m) {
  static const char* names[kMetricCount] = {"crashed", "speed", "forward_speed", "lane", "target_lane",
                                            "success", "distance"};
  return m < kMetricCount ? names[m] : "";
}

// ------------------------------------------------------------------ construction and spawning

Sim::Sim(const Config& cfg) : cfg_(cfg), culler_(cfg.collision_culling) {
  cfg_.validate();
  dt_ = 1.0 / cfg_.simulation_frequency;
  frames_ = cfg_.frames_per_step();
  const size_t n = static_cast<size_t>(cfg_.vehicles_count) + 1;
  v_.reserve(n);
  order_.reserve(n);
  rank_.reserve(n);
  pairs_.reserve(4 * n + 64);
  reset(0);
}

Sim::~Sim() = default;

double Sim::spawn_offset(double speed, double spacing) const {
  // highway-env Vehicle.create_random: spacing * (12 + v) * exp(-5/40 * lanes)
  return spacing * (12.0 + speed) * std::exp(-5.0 / 40.0 * cfg_.lanes_count);
}

Vehicle Sim::make_ego(int32_t lane, double x, double speed) const {
  Vehicle e;
  e.x = x;
  e.y = lane_y(lane);
  e.speed = speed;
  e.lane = e.target_lane = lane;
  e.is_ego = 1;
  e.enable_lane_change = 0;
  e.check_collisions = 1;
  e.target_speed = cfg_.speed_limit;
  return e;
}

Vehicle Sim::make_idm(int32_t lane, double x, double speed) {
  Vehicle c;
  c.x = x;
  c.y = lane_y(lane);
  c.speed = speed;
  c.lane = c.target_lane = lane;
  c.target_speed = speed;
  c.timer = std::fmod((c.x + c.y) * kPi, k::kLaneChangeDelay);
  c.check_collisions = cfg_.other_vehicles_check_collisions ? 1 : 0;
  c.delta = rng_.uniform(k::kDeltaMin, k::kDeltaMax);  // IDMVehicle.randomize_behavior
  return c;
}

void Sim::spawn_highway() {
  const int32_t lane = cfg_.initial_lane_id >= 0 ? cfg_.initial_lane_id : static_cast<int32_t>(rng_.below(cfg_.lanes_count));
  const double ego_off = spawn_offset(cfg_.ego_initial_speed, cfg_.ego_spacing);
  v_.push_back(make_ego(lane, 3 * ego_off + ego_off * rng_.uniform(0.9, 1.1), cfg_.ego_initial_speed));
  double x_max = v_[0].x;
  for (int32_t i = 0; i < cfg_.vehicles_count; ++i) {
    const int32_t l = static_cast<int32_t>(rng_.below(cfg_.lanes_count));
    const double speed = rng_.uniform(0.7 * cfg_.speed_limit, 0.8 * cfg_.speed_limit);
    const double off = spawn_offset(speed, 1.0 / cfg_.vehicles_density);
    // Each new car goes ahead of the furthest car (in any lane) by one gap.
    const double x = x_max + off * rng_.uniform(0.9, 1.1);
    v_.push_back(make_idm(l, x, speed));
    x_max = std::max(x_max, x);
  }
}

void Sim::spawn_overtake() {
  // One slower car ahead in the ego's lane, no other traffic. The ego starts in an inner lane
  // when there is one, so both sides are open.
  int32_t lane = cfg_.initial_lane_id;
  if (lane < 0) {
    lane = cfg_.lanes_count >= 3 ? 1 + static_cast<int32_t>(rng_.below(cfg_.lanes_count - 2))
                                 : static_cast<int32_t>(rng_.below(cfg_.lanes_count));
  }
  v_.push_back(make_ego(lane, 50.0, cfg_.ego_initial_speed));
  const double gap = rng_.uniform(cfg_.overtake_distance_range[0], cfg_.overtake_distance_range[1]);
  const double speed = rng_.uniform(cfg_.overtake_speed_range[0], cfg_.overtake_speed_range[1]);
  Vehicle c = make_idm(lane, 50.0 + gap, speed);
  c.enable_lane_change = 0;
  c.check_collisions = 1;
  v_.push_back(c);
  overtake_car_ = 1;
}

void Sim::reset(uint64_t seed) {
  rng_.seed_with(seed);
  v_.clear();
  overtake_car_ = -1;
  if (cfg_.scenario == Scenario::Highway)
    spawn_highway();
  else
    spawn_overtake();
  begin_episode();
}

void Sim::load_scene(const std::vector<Vehicle>& cars) {
  if (cars.empty() || !cars[0].is_ego) throw std::invalid_argument("load_scene: the first car must be the ego");
  for (size_t i = 1; i < cars.size(); ++i)
    if (cars[i].is_ego) throw std::invalid_argument("load_scene: car " + std::to_string(i) + " is a second ego");
  v_ = cars;
  overtake_car_ = -1;
  begin_episode();
}

void Sim::begin_episode() {
  refresh();
  time_ = 0;
  steps_ = 0;
  crashed_ = offroad_ = success_ = passed_ = false;
  sum_speed_ = sum_forward_ = 0;
  ego_lateral_command_ = 0;
  x_start_ = v_[0].x;
  start_lane_ = v_[0].lane;
  const int32_t l = v_[0].lane;
  skill_lane_[kAccelerate] = skill_lane_[kDecelerate] = l;
  skill_lane_[kMergeLeft] = std::max(0, l - 1);
  skill_lane_[kMergeRight] = std::min(cfg_.lanes_count - 1, l + 1);
  for (double& s : skill_speed_) s = v_[0].speed;
  prof_ = Profile{};
}

// ------------------------------------------------------------------ lanes and neighbours

RoadGeometry Sim::geometry() const {
  return {cfg_.lane_width, cfg_.lanes_count, cfg_.ego_speed_range[0], cfg_.ego_speed_range[1],
          cfg_.highway_env_compat()};
}
int32_t Sim::closest_lane(double y) const { return highway::closest_lane(geometry(), y); }
uint32_t Sim::lane_mask(double y) const { return highway::lane_mask(geometry(), y); }

void Sim::refresh() {
  const int32_t n = static_cast<int32_t>(v_.size());
  for (auto& c : v_) {
    c.lane = closest_lane(c.y);
    c.lane_mask = lane_mask(c.y);
    c.cos_h = std::cos(c.heading);
    c.sin_h = std::sin(c.heading);
  }
  order_.resize(n);
  rank_.resize(n);
  for (int32_t i = 0; i < n; ++i) order_[i] = i;
  std::sort(order_.begin(), order_.end(), [&](int32_t a, int32_t b) {
    return v_[a].x < v_[b].x || (v_[a].x == v_[b].x && a < b);
  });
  for (int32_t r = 0; r < n; ++r) rank_[order_[r]] = r;
}

void Sim::sort_order() {
  // Insertion sort: the order barely changes between frames, so this is O(n).
  const int32_t n = static_cast<int32_t>(order_.size());
  for (int32_t r = 1; r < n; ++r) {
    const int32_t id = order_[r];
    const double x = v_[id].x;
    int32_t q = r - 1;
    while (q >= 0 && (v_[order_[q]].x > x || (v_[order_[q]].x == x && order_[q] > id))) {
      order_[q + 1] = order_[q];
      --q;
    }
    order_[q + 1] = id;
  }
  for (int32_t r = 0; r < n; ++r) rank_[order_[r]] = r;
}

int32_t Sim::front_in(int32_t i, int32_t lane) const {
  if (lane < 0 || lane >= cfg_.lanes_count) return -1;
  return front_among(i, 1u << lane);
}

int32_t Sim::rear_in(int32_t i, int32_t lane) const {
  if (lane < 0 || lane >= cfg_.lanes_count) return -1;
  return rear_among(i, 1u << lane);
}

int32_t Sim::front_among(int32_t i, uint32_t lanes) const {
  const double s = v_[i].x;
  const int32_t r = rank_[i], n = static_cast<int32_t>(order_.size());
  // Cars at exactly the same s sort before us by id; they count as "ahead" (s_v >= s).
  for (int32_t q = r - 1; q >= 0 && v_[order_[q]].x == s; --q)
    if (v_[order_[q]].lane_mask & lanes) return order_[q];
  for (int32_t q = r + 1; q < n; ++q)
    if (v_[order_[q]].lane_mask & lanes) return order_[q];
  return -1;
}

int32_t Sim::rear_among(int32_t i, uint32_t lanes) const {
  const double s = v_[i].x;
  for (int32_t q = rank_[i] - 1; q >= 0; --q) {
    const Vehicle& c = v_[order_[q]];
    if (c.x < s && (c.lane_mask & lanes)) return order_[q];
  }
  return -1;
}

std::pair<int32_t, int32_t> Sim::neighbours(int32_t i, int32_t lane) const {
  return {front_in(i, lane), rear_in(i, lane)};
}

// ------------------------------------------------------------------ IDM, MOBIL, steering

double Sim::desired_gap(int32_t ego, int32_t front) const {
  const Vehicle& e = v_[ego];
  const Vehicle& f = v_[front];
  const double ce = e.cos_h, se = e.sin_h;
  // Speed difference projected on the follower's direction.
  const double dv = (e.speed * ce - f.speed * f.cos_h) * ce + (e.speed * se - f.speed * f.sin_h) * se;
  const double ab = -k::kComfortAccMax * k::kComfortAccMin;
  return k::kDistanceWanted + e.speed * k::kTimeWanted + e.speed * dv / (2 * std::sqrt(ab));
}

double Sim::idm_acceleration(int32_t self, int32_t ego, int32_t front) const {
  if (ego < 0) return 0;
  const Vehicle& e = v_[ego];
  // highway-env's continuous ego has no target speed (0): every car then predicts it to brake
  // hard and refuses to cut in front of it. Ours predicts it as a car at the speed limit.
  const double ego_target = cfg_.highway_env_compat() ? 0.0 : cfg_.speed_limit;
  const double target = clampd(e.is_ego ? ego_target : e.target_speed, 0, cfg_.speed_limit);
  // (v / v0)^delta as exp(delta log(v / v0)): half the cost of pow, and 0 at v = 0 as well.
  const double ratio = std::max(e.speed, 0.0) / std::abs(not_zero(target));
  double a = k::kComfortAccMax * (1 - std::exp(v_[self].delta * std::log(ratio)));
  if (front >= 0) {
    const double d = v_[front].x - e.x;
    const double r = desired_gap(ego, front) / not_zero(d);
    a -= k::kComfortAccMax * r * r;
  }
  return a;
}

bool Sim::mobil(int32_t i, int32_t lane) const {
  // Is the manoeuvre unsafe for the new follower?
  const auto [new_preceding, new_following] = neighbours(i, lane);
  const double new_following_a = idm_acceleration(i, new_following, new_preceding);
  const double new_following_pred_a = idm_acceleration(i, new_following, i);
  if (new_following_pred_a < -k::kLaneChangeMaxBrakingImposed) return false;
  // Is there an acceleration advantage for me (and, with politeness, my followers)?
  const auto [old_preceding, old_following] = neighbours(i, v_[i].lane);
  const double self_pred_a = idm_acceleration(i, i, new_preceding);
  const double self_a = idm_acceleration(i, i, old_preceding);
  const double old_following_a = idm_acceleration(i, old_following, i);
  const double old_following_pred_a = idm_acceleration(i, old_following, old_preceding);
  const double jerk = self_pred_a - self_a +
                      k::kPoliteness * (new_following_pred_a - new_following_a + old_following_pred_a - old_following_a);
  return jerk >= k::kLaneChangeMinAccGain;
}

void Sim::change_lane_policy(int32_t i) {
  Vehicle& c = v_[i];
  if (c.lane != c.target_lane) {
    // Abort if another car is changing into the same lane just ahead of us.
    const int32_t n = static_cast<int32_t>(v_.size());
    for (int32_t j = 0; j < n; ++j) {
      const Vehicle& o = v_[j];
      if (j == i || o.is_ego || o.lane == c.target_lane || o.target_lane != c.target_lane) continue;
      const double d = o.x - c.x;
      if (0 < d && d < desired_gap(i, j)) {
        c.target_lane = c.lane;
        break;
      }
    }
    return;
  }
  if (!(k::kLaneChangeDelay < c.timer)) return;
  c.timer = 0;
  Clock::time_point t0;
  if (profiling_) t0 = Clock::now();
  for (int32_t l : {c.lane - 1, c.lane + 1}) {
    if (l < 0 || l >= cfg_.lanes_count) continue;
    if (std::abs(c.y - lane_y(l)) > 2 * cfg_.lane_width) continue;  // is_reachable_from
    if (std::abs(c.speed) < 1) continue;
    if (mobil(i, l)) c.target_lane = l;
  }
  if (profiling_) {
    prof_.mobil_s += seconds_since(t0);
    ++prof_.mobil_calls;
  }
}

double Sim::idm_steering_tan(int32_t i, int32_t lane) const {
  const Vehicle& c = v_[i];
  const double lateral = c.y - lane_y(lane);
  const double lateral_speed_command = -k::kKpLateral * lateral;
  const double heading_command = std::asin(clampd(lateral_speed_command / not_zero(c.speed), -1, 1));
  const double heading_ref = clampd(heading_command, -kPi / 4, kPi / 4);  // the lane heading is 0
  const double err = heading_ref - c.heading;
  const double heading_rate_command = k::kKpHeading * (cfg_.highway_env_compat() ? wrap_to_pi_python(err) : wrap_to_pi(err));
  const double s = clampd(k::kLength / 2 / not_zero(c.speed) * heading_rate_command, -1, 1);
  // steering = atan(2 tan(asin(s))) clipped to +-pi/3; the model only needs its tangent.
  const double t = std::abs(s) < 1 ? 2 * s / std::sqrt(1 - s * s) : std::copysign(k::kMaxSteeringTan, s);
  return clampd(t, -k::kMaxSteeringTan, k::kMaxSteeringTan);
}

double Sim::ego_lateral_steering_tan() const {
  // The steering controller above with the lateral-speed command in place of the lane loop:
  // the heading tracks asin(v_lat / v) with time constant kTauHeading, so the lateral position
  // integrates the command (first order), which a learner can control; raw steering at 25 m/s
  // is a double integrator that turns the car by ~0.9 rad in one 0.2 s step at full deflection.
  const Vehicle& c = v_[0];
  // Road-edge assist: the command cannot push the car beyond the outer lanes' centres (it is
  // limited to closing the distance to them in 0.5 s), so a merge towards a missing lane
  // keeps the car on the road instead of ending the episode.
  const double y_lo = lane_y(0), y_hi = lane_y(cfg_.lanes_count - 1);
  const double command = clampd(ego_lateral_command_, (y_lo - c.y) / 0.5, (y_hi - c.y) / 0.5);
  const double heading_ref = std::asin(clampd(command / not_zero(c.speed), -1, 1));
  const double heading_rate_command = k::kKpHeading * wrap_to_pi(clampd(heading_ref, -kPi / 4, kPi / 4) - c.heading);
  const double s = clampd(k::kLength / 2 / not_zero(c.speed) * heading_rate_command, -1, 1);
  const double t = std::abs(s) < 1 ? 2 * s / std::sqrt(1 - s * s) : std::copysign(k::kMaxSteeringTan, s);
  return clampd(t, std::tan(cfg_.steering_range[0]), std::tan(cfg_.steering_range[1]));
}

void Sim::idm_act(int32_t i) {
  Vehicle& c = v_[i];
  if (c.crashed) return;
  if (c.enable_lane_change) change_lane_policy(i);
  c.steer_tan = idm_steering_tan(i, c.target_lane);
  c.acc = idm_command(i);
}

double Sim::idm_command(int32_t i) const {
  const Vehicle& c = v_[i];
  double a = idm_acceleration(i, i, front_in(i, c.lane));
  // While changing lanes, respect the leaders of both lanes.
  if (c.lane != c.target_lane) a = std::min(a, idm_acceleration(i, i, front_in(i, c.target_lane)));
  return clampd(a, -k::kAccMax, k::kAccMax);
}

// ------------------------------------------------------------------ kinematics and frames

void Sim::set_ego_action(double acc, double steering_angle) {
  v_[0].acc = acc;
  v_[0].steer_tan = std::tan(steering_angle);
}

void Sim::collide() {
  culler_.candidates(v_, order_, dt_, pairs_);
  if (profiling_) prof_.candidate_pairs += pairs_.size();
  if (cfg_.highway_env_compat()) return collide_highway_env();
  for (const auto& [pi, pj] : pairs_) {
    // Test each pair in a physical order (rear car first), not by id: the outcome then does not
    // depend on how the cars are numbered either.
    const bool swap = v_[pj].x < v_[pi].x || (v_[pj].x == v_[pi].x && v_[pj].y < v_[pi].y);
    Vehicle& a = v_[swap ? pj : pi];
    Vehicle& b = v_[swap ? pi : pj];
    const SatResult r = sat_test(rect_of(a), rect_of(b), a.speed * a.cos_h * dt_, a.speed * a.sin_h * dt_,
                                 b.speed * b.cos_h * dt_, b.speed * b.sin_h * dt_);
    if (!r.will_intersect) continue;  // "intersecting now" implies "will intersect"
    if (profiling_) ++prof_.swept_hits, ++prof_.fcl_calls;
    // Push apart by half the minimum translation each (summed, so pair order cannot matter);
    // the push is applied, and the cars marked crashed, on their next move.
    a.impact_x += r.tx / 2, a.impact_y += r.ty / 2, a.has_impact = 1;
    b.impact_x -= r.tx / 2, b.impact_y -= r.ty / 2, b.has_impact = 1;
    if (narrow_.intersecting(rect_of(a), rect_of(b))) a.crashed = b.crashed = 1;
  }
}

void Sim::collide_highway_env() {
  // highway-env's Road.step: pairs in list (id) order, the lower id first; its distance
  // pre-check uses the lower id's speed only (so it may skip a pair the swept test would catch);
  // a later push replaces an earlier one; "intersecting now" is the separating-axis answer.
  static const double diag = std::sqrt(k::kLength * k::kLength + k::kWidth * k::kWidth);
  for (const auto& [i, j] : pairs_) {
    Vehicle& a = v_[i];
    Vehicle& b = v_[j];
    if (std::hypot(b.x - a.x, b.y - a.y) > diag + a.speed * dt_) continue;
    const SatResult r = sat_test(rect_of(a), rect_of(b), a.speed * a.cos_h * dt_, a.speed * a.sin_h * dt_,
                                 b.speed * b.cos_h * dt_, b.speed * b.sin_h * dt_, true);
    if (r.will_intersect) {
      if (profiling_) ++prof_.swept_hits;
      a.impact_x = r.tx / 2, a.impact_y = r.ty / 2, a.has_impact = 1;
      b.impact_x = -r.tx / 2, b.impact_y = -r.ty / 2, b.has_impact = 1;
    }
    if (r.intersecting) a.crashed = b.crashed = 1;
  }
}

void Sim::frame() {
  const int32_t n = static_cast<int32_t>(v_.size());
  Clock::time_point t0, t1, t2, t3;
  if (profiling_) t0 = Clock::now();
  for (int32_t i = 0; i < n; ++i)
    if (!v_[i].is_ego) idm_act(i);
  if (cfg_.steering_mode == SteeringMode::LateralSpeed) v_[0].steer_tan = ego_lateral_steering_tan();
  if (profiling_) t1 = Clock::now();
  kernels().move_cars(v_.data(), v_.size(), dt_, geometry());
  if (profiling_) t2 = Clock::now();
  sort_order();
  if (profiling_) t3 = Clock::now();
  collide();
  if (profiling_) {
    const auto t4 = Clock::now();
    prof_.act_s += std::chrono::duration<double>(t1 - t0).count();
    prof_.step_s += std::chrono::duration<double>(t2 - t1).count();
    prof_.sort_s += std::chrono::duration<double>(t3 - t2).count();
    prof_.collide_s += std::chrono::duration<double>(t4 - t3).count();
    ++prof_.frames;
  }
}

bool Sim::ego_on_road() const {
  const Vehicle& e = v_[0];
  const double lat = e.y - lane_y(closest_lane(e.y));
  // highway-env's lane.on_lane counts a car length beyond either end of the road.
  const double margin = cfg_.highway_env_compat() ? k::kLength : 0.0;
  return std::abs(lat) <= cfg_.lane_width / 2 && e.x >= -margin && e.x < cfg_.road_length + margin;
}

StepOut Sim::step(double accel_action, double steer_action) {
  const auto lmap = [](double u, const double r[2]) { return r[0] + (u + 1) * 0.5 * (r[1] - r[0]); };
  if (cfg_.steering_mode == SteeringMode::LateralSpeed) {
    ego_lateral_command_ = steer_action * cfg_.lateral_speed_max;
    set_ego_action(lmap(accel_action, cfg_.acceleration_range), 0.0);  // frame() steers
  } else {
    set_ego_action(lmap(accel_action, cfg_.acceleration_range), lmap(steer_action, cfg_.steering_range));
  }
  for (int32_t f = 0; f < frames_; ++f) frame();
  time_ += 1.0 / cfg_.policy_frequency;
  ++steps_;
  StepOut out;
  finish_step(out);
  return out;
}

void Sim::finish_step(StepOut& out) {
  const Vehicle& e = v_[0];
  const bool on_road = ego_on_road();
  if (e.crashed) crashed_ = true;
  if (!on_road && cfg_.offroad_terminal) {
    offroad_ = true;
    if (!cfg_.highway_env_compat()) crashed_ = true;  // highway-env ends the episode but not as a crash
  }
  const double forward = e.speed * std::cos(e.heading);
  sum_speed_ += std::abs(e.speed);
  sum_forward_ += forward;
  // highway-env HighwayEnv._reward, on the forward speed.
  const double lane_r = static_cast<double>(e.lane) / std::max(cfg_.lanes_count - 1, 1);
  const double lo = cfg_.reward_speed_range[0], hi = cfg_.reward_speed_range[1];
  const double speed_r = clampd((forward - lo) / (hi - lo), 0, 1);
  double r = cfg_.collision_reward * (e.crashed ? 1.0 : 0.0) + cfg_.right_lane_reward * lane_r +
             cfg_.high_speed_reward * speed_r;
  if (cfg_.normalize_reward)
    r = (r - cfg_.collision_reward) / (cfg_.high_speed_reward + cfg_.right_lane_reward - cfg_.collision_reward);
  if (!on_road) r = 0;
  bool terminated = crashed_ || offroad_;
  if (cfg_.scenario == Scenario::Overtake) {
    if (overtake_car_ >= 0 && e.x - v_[overtake_car_].x > k::kLength) passed_ = true;
    const bool back = e.lane == start_lane_ && std::abs(e.y - lane_y(start_lane_)) <= 0.1 * cfg_.lane_width;
    if (!success_ && !crashed_ && passed_ && back) {
      success_ = true;
      r += cfg_.success_reward;
    }
    if (success_ && cfg_.terminate_on_success) terminated = true;
  } else {
    success_ = !crashed_ && steps_ >= cfg_.max_episode_steps();
  }
  out.reward = r;
  out.terminated = terminated;
}

void Sim::metrics(double* out) const {
  const Vehicle& e = v_[0];
  out[0] = crashed_ ? 1 : 0;
  out[1] = steps_ ? sum_speed_ / steps_ : std::abs(e.speed);
  out[2] = steps_ ? sum_forward_ / steps_ : e.speed * std::cos(e.heading);
  out[3] = e.lane;
  out[4] = start_lane_;
  out[5] = success_ ? 1 : 0;
  out[6] = e.x - x_start_;
}

}  // namespace highway

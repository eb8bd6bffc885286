// Save / restore of the full simulation state, byte-exact: every field written one by one (no
// struct padding in the blob), tagged with a fingerprint of the configuration.
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "highway_sim.hpp"

namespace highway {

namespace {

constexpr uint32_t kMagic = 0x31595748;  // "HWY1"
constexpr uint32_t kVersion = 2;

struct Out {
  std::vector<uint8_t> b;
  template <class T>
  void put(T v) {
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    b.insert(b.end(), p, p + sizeof(T));
  }
};

struct In {
  const uint8_t* p;
  const uint8_t* end;
  template <class T>
  T get() {
    if (static_cast<size_t>(end - p) < sizeof(T)) throw std::runtime_error("highway state: truncated blob");
    T v;
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
    return v;
  }
};

uint64_t fingerprint(const Config& c) {
  // FNV-1a over every configuration value, so a blob from another configuration is rejected.
  uint64_t h = 1469598103934665603ULL;
  auto mix = [&](const void* d, size_t n) {
    const auto* q = static_cast<const uint8_t*>(d);
    for (size_t i = 0; i < n; ++i) h = (h ^ q[i]) * 1099511628211ULL;
  };
  auto u = [&](uint64_t x) { mix(&x, sizeof x); };
  auto f = [&](double x) { mix(&x, sizeof x); };
  u(static_cast<uint32_t>(c.scenario)), u(static_cast<uint32_t>(c.observation)), u(c.lanes_count), u(c.vehicles_count);
  f(c.vehicles_density), f(c.simulation_frequency), f(c.policy_frequency), f(c.duration), f(c.ego_spacing);
  u(static_cast<uint64_t>(c.initial_lane_id)), f(c.ego_initial_speed), f(c.collision_reward), f(c.right_lane_reward);
  f(c.high_speed_reward), f(c.reward_speed_range[0]), f(c.reward_speed_range[1]), u(c.normalize_reward);
  u(c.offroad_terminal), u(c.other_vehicles_check_collisions), f(c.acceleration_range[0]), f(c.acceleration_range[1]);
  f(c.steering_range[0]), f(c.steering_range[1]), f(c.ego_speed_range[0]), f(c.ego_speed_range[1]);
  u(static_cast<uint32_t>(c.steering_mode)), f(c.lateral_speed_max);
  f(c.lane_width), f(c.road_length), f(c.speed_limit), f(c.perception_distance), f(c.merge_safe_braking);
  f(c.accelerate_headway), u(c.accelerate_holds_lane), f(c.accelerate_crash_reward);
  // Mixed in only when on, so that blobs saved before the key existed still restore.
  if (c.compat != Compat::None) u(static_cast<uint32_t>(c.compat));
  f(c.overtake_distance_range[0]), f(c.overtake_distance_range[1]), f(c.overtake_speed_range[0]);
  f(c.overtake_speed_range[1]), f(c.success_reward), u(c.terminate_on_success);
  return h;  // the culling variant is left out on purpose: it does not change results
}

}  // namespace

std::vector<uint8_t> Sim::save() const {
  Out o;
  o.put(kMagic), o.put(kVersion), o.put(fingerprint(cfg_));
  for (int i = 0; i < 4; ++i) o.put(rng_.state()[i]);
  o.put(time_), o.put(steps_);
  o.put<uint8_t>(crashed_), o.put<uint8_t>(offroad_), o.put<uint8_t>(success_), o.put<uint8_t>(passed_);
  o.put(sum_speed_), o.put(sum_forward_), o.put(x_start_), o.put(start_lane_), o.put(overtake_car_);
  o.put(ego_lateral_command_);
  for (uint32_t s = 0; s < kSkillCount; ++s) o.put(skill_lane_[s]), o.put(skill_speed_[s]);
  o.put<uint32_t>(static_cast<uint32_t>(v_.size()));
  for (const Vehicle& c : v_) {
    o.put(c.x), o.put(c.y), o.put(c.heading), o.put(c.speed), o.put(c.acc), o.put(c.steer_tan);
    o.put(c.target_speed), o.put(c.delta), o.put(c.timer), o.put(c.impact_x), o.put(c.impact_y);
    o.put(c.lane), o.put(c.target_lane), o.put(c.lane_mask);
    o.put(c.crashed), o.put(c.has_impact), o.put(c.is_ego), o.put(c.enable_lane_change), o.put(c.check_collisions);
  }
  for (int32_t id : order_) o.put(id);
  return o.b;
}

void Sim::restore(const uint8_t* data, size_t size) {
  if (!data || size == 0) throw std::runtime_error("highway state: empty blob");
  In in{data, data + size};
  if (in.get<uint32_t>() != kMagic) throw std::runtime_error("highway state: not a highway state (bad magic)");
  const uint32_t ver = in.get<uint32_t>();
  if (ver != kVersion)
    throw std::runtime_error("highway state: format version " + std::to_string(ver) + ", expected " + std::to_string(kVersion));
  if (in.get<uint64_t>() != fingerprint(cfg_))
    throw std::runtime_error("highway state: saved under a different configuration");
  uint64_t s[4];
  for (auto& w : s) w = in.get<uint64_t>();
  const double time = in.get<double>();
  const uint32_t steps = in.get<uint32_t>();
  const bool crashed = in.get<uint8_t>(), offroad = in.get<uint8_t>(), success = in.get<uint8_t>(), passed = in.get<uint8_t>();
  const double sum_speed = in.get<double>(), sum_forward = in.get<double>(), x_start = in.get<double>();
  const int32_t start_lane = in.get<int32_t>(), car = in.get<int32_t>();
  const double lateral_command = in.get<double>();
  int32_t sl[kSkillCount];
  double ss[kSkillCount];
  for (uint32_t k = 0; k < kSkillCount; ++k) sl[k] = in.get<int32_t>(), ss[k] = in.get<double>();
  const uint32_t n = in.get<uint32_t>();
  if (n == 0 || n > static_cast<uint32_t>(cfg_.vehicles_count) + 1 || n > static_cast<size_t>(in.end - in.p) / 8)
    throw std::runtime_error("highway state: vehicle count " + std::to_string(n) + " out of range");
  std::vector<Vehicle> vs(n);
  for (Vehicle& c : vs) {
    c.x = in.get<double>(), c.y = in.get<double>(), c.heading = in.get<double>(), c.speed = in.get<double>();
    c.acc = in.get<double>(), c.steer_tan = in.get<double>(), c.target_speed = in.get<double>();
    c.delta = in.get<double>(), c.timer = in.get<double>(), c.impact_x = in.get<double>(), c.impact_y = in.get<double>();
    c.lane = in.get<int32_t>(), c.target_lane = in.get<int32_t>(), c.lane_mask = in.get<uint32_t>();
    c.crashed = in.get<uint8_t>(), c.has_impact = in.get<uint8_t>(), c.is_ego = in.get<uint8_t>();
    c.enable_lane_change = in.get<uint8_t>(), c.check_collisions = in.get<uint8_t>();
    c.cos_h = std::cos(c.heading), c.sin_h = std::sin(c.heading);
    if (c.lane < 0 || c.lane >= cfg_.lanes_count || c.target_lane < 0 || c.target_lane >= cfg_.lanes_count)
      throw std::runtime_error("highway state: lane index out of range");
  }
  if (!vs[0].is_ego) throw std::runtime_error("highway state: vehicle 0 is not the ego");
  std::vector<int32_t> order(n);
  std::vector<uint8_t> seen(n, 0);
  for (auto& id : order) {
    id = in.get<int32_t>();
    if (id < 0 || static_cast<uint32_t>(id) >= n || seen[id]) throw std::runtime_error("highway state: bad vehicle order");
    seen[id] = 1;
  }
  if (in.p != in.end) throw std::runtime_error("highway state: trailing bytes");
  if (car < -1 || car >= static_cast<int32_t>(n) || start_lane < 0 || start_lane >= cfg_.lanes_count)
    throw std::runtime_error("highway state: index out of range");
  // Everything checked: commit.
  rng_.set_state(s);
  time_ = time, steps_ = steps;
  crashed_ = crashed, offroad_ = offroad, success_ = success, passed_ = passed;
  sum_speed_ = sum_speed, sum_forward_ = sum_forward, x_start_ = x_start, start_lane_ = start_lane, overtake_car_ = car;
  ego_lateral_command_ = lateral_command;
  for (uint32_t k = 0; k < kSkillCount; ++k) skill_lane_[k] = sl[k], skill_speed_[k] = ss[k];
  v_ = std::move(vs);
  order_ = std::move(order);
  rank_.resize(n);
  for (uint32_t r = 0; r < n; ++r) rank_[order_[r]] = static_cast<int32_t>(r);
}

}  // namespace highway

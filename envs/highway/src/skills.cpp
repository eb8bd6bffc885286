// The four option skills (the paper's accelerate, decelerate, merge left, merge right): a start
// state sampler, a shaped reward and a done test each. Rewards are dense and bounded so a DDPG
// learner gets signal from the first step: lateral error to the skill's lane, heading, speed
// error to the skill's goal speed; +1 while the done test holds; -3 on a crash or leaving the road.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "highway_sim.hpp"

namespace highway {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kAccelerateHoldSeconds = 5.0;
double wrap(double x) { return x - 2 * kPi * std::floor((x + kPi) / (2 * kPi)); }
}  // namespace

void Sim::clear_around(int32_t lane, double x_from, double x_to) {
  // Remove traffic (never the ego) from a stretch of a lane, keeping the overtake car's index.
  const uint32_t bit = 1u << lane;
  std::vector<Vehicle> kept;
  kept.reserve(v_.size());
  int32_t new_car = -1;
  for (int32_t i = 0; i < static_cast<int32_t>(v_.size()); ++i) {
    const Vehicle& c = v_[i];
    const bool drop = !c.is_ego && (c.lane_mask & bit) && c.x >= x_from && c.x <= x_to;
    if (drop) continue;
    if (i == overtake_car_) new_car = static_cast<int32_t>(kept.size());
    kept.push_back(c);
  }
  v_.swap(kept);
  overtake_car_ = new_car;
  refresh();
}

void Sim::skill_reset(uint32_t skill, uint64_t seed) {
  if (skill >= kSkillCount) throw std::out_of_range("skill index " + std::to_string(skill) + " out of range (4 skills)");
  const int32_t lanes = cfg_.lanes_count;
  if ((skill == kMergeLeft || skill == kMergeRight) && lanes < 2)
    throw std::invalid_argument(std::string(skill_name(skill)) + " needs lanes_count >= 2");
  reset(seed ^ (0x9e3779b97f4a7c15ULL * (skill + 1)));
  // Start lane: any lane, or one that has the neighbour lane the merge goes to.
  int32_t lo = 0, hi = lanes - 1;
  if (skill == kMergeLeft) lo = 1;
  if (skill == kMergeRight) hi = lanes - 2;
  const int32_t lane = lo + static_cast<int32_t>(rng_.below(static_cast<uint32_t>(hi - lo + 1)));
  Vehicle& e = v_[0];
  // Lane keepers start off-centre and turned (as after a merge, when a planner hands over to
  // them); merges start near the centre.
  const bool keeper = skill == kAccelerate || skill == kDecelerate;
  e.y = lane_y(lane) + (keeper ? rng_.uniform(-1.2, 1.2) : rng_.uniform(-0.5, 0.5));
  e.heading = keeper ? rng_.uniform(-0.15, 0.15) : rng_.uniform(-0.03, 0.03);
  if (skill == kAccelerate)
    e.speed = rng_.uniform(15, 35);
  else if (skill == kDecelerate)
    e.speed = rng_.uniform(22, 30);
  else
    e.speed = rng_.uniform(20, 28);
  e.speed = std::min(std::max(e.speed, cfg_.ego_speed_range[0]), cfg_.ego_speed_range[1]);
  refresh();
  // Clear the stretch the skill needs so its episodes start safe (traffic elsewhere stays).
  const double x = e.x;
  // accelerate: a quarter of the episodes in the traffic as it is (only the car's own spot
  // cleared), a quarter on a clear stretch, half behind a slower car placed close ahead.
  const uint32_t accelerate_start = skill == kAccelerate ? rng_.below(4) : 0;
  if (skill == kAccelerate && accelerate_start == 1) clear_around(lane, x - 10, x + 20);
  if (skill == kAccelerate && accelerate_start != 1) {
    clear_around(lane, x - 20, x + 40);  // slower cars beyond 40 m teach the cap
    // Slower car close ahead (gap 20-60 m, 2-8 m/s slower): the planner hands over to
    // accelerate right behind cars, so braking to a safe gap has to be learned, not only the
    // free-road speed-up.
    if (accelerate_start >= 2) {
      clear_around(lane, x + 40, x + 80);  // room for the placed car
      Vehicle& ego = v_[0];  // clear_around reallocated v_: `e` is stale here
      ego.speed = std::max(ego.speed, 22.0);
      const double vf = std::max(12.0, ego.speed - rng_.uniform(2, 8));
      Vehicle f = make_idm(lane, x + k::kLength + rng_.uniform(20, 60), vf);
      f.enable_lane_change = 0;  // the lesson is following it, not waiting for it to leave
      v_.push_back(f);
      refresh();
    }
  }
  if (skill == kDecelerate) clear_around(lane, x - 20, x + 25);
  if (skill == kMergeLeft || skill == kMergeRight) {
    const int32_t target = skill == kMergeLeft ? lane - 1 : lane + 1;
    clear_around(lane, x - 40, x + 40);
    clear_around(target, x - 40, x + 40);
  }
  const uint64_t keep_rng[4] = {rng_.state()[0], rng_.state()[1], rng_.state()[2], rng_.state()[3]};
  begin_episode();
  rng_.set_state(keep_rng);
  if (skill == kMergeLeft) skill_lane_[kMergeLeft] = lane - 1;
  if (skill == kMergeRight) skill_lane_[kMergeRight] = lane + 1;
  // The target-lane feature l1 is drawn at random in skill episodes: the option policies must
  // not learn to depend on it (the planner gives it meaning).
  start_lane_ = static_cast<int32_t>(rng_.below(static_cast<uint32_t>(lanes)));
}

double Sim::accelerate_goal(int32_t front) const {
  // The highest safe speed: the top of the reward range, capped behind the car ahead so that it
  // is closed on at most (gap - safe gap) / 2 s faster than its speed (safe gap: 10 m +
  // accelerate_headway). An option that runs into the car ahead is useless to a planner that
  // decides once a volley.
  const Vehicle& e = v_[0];
  double goal = std::min(cfg_.reward_speed_range[1], cfg_.ego_speed_range[1]);
  if (front >= 0) {
    const double vf = v_[front].speed * std::cos(v_[front].heading);
    const double gap = v_[front].x - e.x - k::kLength;
    goal = std::min(goal, vf + (gap - 10 - cfg_.accelerate_headway * vf) / 2);
  }
  return std::max(goal, cfg_.ego_speed_range[0]);
}

double Sim::skill_goal_speed(uint32_t skill) const {
  const Vehicle& e = v_[0];
  const double vmin = cfg_.ego_speed_range[0];
  if (skill == kAccelerate) return accelerate_goal(front_among(0, e.lane_mask));
  if (skill == kDecelerate) {
    double goal = cfg_.reward_speed_range[0];
    const int32_t f = front_among(0, e.lane_mask);
    if (f >= 0 && v_[f].x - e.x <= 60) goal = std::min(goal, v_[f].speed * std::cos(v_[f].heading) - 2);
    return std::max(goal, vmin);
  }
  return skill_speed_[skill];
}

bool Sim::skill_available(uint32_t skill) const {
  if (skill >= kSkillCount) throw std::out_of_range("skill index " + std::to_string(skill) + " out of range (4 skills)");
  if (skill == kAccelerate || skill == kDecelerate) return true;
  const int32_t lane = v_[0].lane + (skill == kMergeLeft ? -1 : 1);
  if (lane < 0 || lane >= cfg_.lanes_count) return false;
  const auto [front, rear] = neighbours(0, lane);
  // The ego's own braking counts the car ahead only (its IDM free-road term brakes above the
  // speed limit, which is no reason to stay out of an empty lane).
  const double ego_braking = idm_acceleration(0, 0, front) - idm_acceleration(0, 0, -1);
  return idm_acceleration(rear, rear, 0) >= -cfg_.merge_safe_braking && ego_braking >= -cfg_.merge_safe_braking;
}

void Sim::skill_status(uint32_t skill, double* reward, bool* done) const {
  if (skill >= kSkillCount) throw std::out_of_range("skill index " + std::to_string(skill) + " out of range (4 skills)");
  const Vehicle& e = v_[0];
  // accelerate / decelerate keep the lane the car is in; merges go to the lane chosen at start.
  const bool nearest_lane = skill == kDecelerate || (skill == kAccelerate && !cfg_.accelerate_holds_lane);
  const int32_t lane = nearest_lane ? e.lane : skill_lane_[skill];
  const double ey = e.y - lane_y(lane);
  const double psi = wrap(e.heading);
  const double forward = e.speed * std::cos(psi);
  const double goal = skill_goal_speed(skill);
  const double dv = forward - goal;
  double r = -std::min(std::abs(ey) / cfg_.lane_width, 1.5) - 0.5 * std::min(std::abs(psi) / 0.2, 1.0);
  bool ok = std::abs(ey) <= 0.1 * cfg_.lane_width && std::abs(psi) <= 0.05;
  // A merge is done once the car is well inside the target lane, whatever its heading: the
  // observation cannot tell the target lane's centre from the start lane's, so a settled stop
  // there is not learnable without memory, and a lane keeper takes over after a merge anyway.
  if (skill == kMergeLeft || skill == kMergeRight) ok = e.lane == lane && std::abs(ey) <= 0.25 * cfg_.lane_width;
  if (skill == kAccelerate) {
    // Saturating late (3 = 30 m/s off): far above a goal capped behind a slow car, braking
    // must still pay.
    r -= std::min(std::abs(dv) / 10, 3.0);
    // Time-gap penalty below 1.5 s (up to -2 at touching): a dense braking signal long before
    // a crash would teach it; the goal's safe gap (10 m + 1.5 s) is just outside it.
    const int32_t f = front_among(0, e.lane_mask);
    if (f >= 0) {
      const double gap = v_[f].x - e.x - k::kLength;
      r -= 2 * std::min(std::max(1.0 - gap / (cfg_.accelerate_headway * std::max(forward, 1.0)), 0.0), 1.0);
    }
    // Done only at a settled goal: the free-road speed, or following the car ahead at its speed
    // (goal = its speed at the safe gap). Ending on a transient goal would end the episodes
    // before the option ever has to brake for a slower car.
    const bool free_road = goal >= std::min(cfg_.reward_speed_range[1], cfg_.ego_speed_range[1]) - 1e-9;
    const bool following = f >= 0 && std::abs(goal - v_[f].speed * std::cos(v_[f].heading)) <= 1.0;
    ok = ok && std::abs(dv) <= 1.0 && (free_road || following);
  } else if (skill == kDecelerate) {
    r -= std::min(std::max(dv, 0.0) / 10 + std::max(-dv, 0.0) / 20, 1.0);  // overshooting costs less
    ok = ok && dv <= 0.5;
  } else {
    r -= 0.5 * std::min(std::abs(dv) / 10, 1.0);
  }
  if (ok) r += 1;
  // accelerate's crash costs more: it is the only skill that drives into traffic at speed.
  if (crashed_) r = skill == kAccelerate ? cfg_.accelerate_crash_reward : -3, ok = false;
  *reward = r;
  // accelerate's episodes end at a settled goal only once it has driven 5 s: a planner leaves it
  // in charge for many volleys, so holding the goal (not overshooting past 30 m/s into the next
  // car) must be learned as well as reaching it.
  *done = ok && (skill != kAccelerate || time_ >= kAccelerateHoldSeconds - 1e-9);
}

}  // namespace highway

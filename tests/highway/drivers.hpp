// Scripted controllers over the relational observation, shared by the tests.
#pragma once
#include <algorithm>
#include <cmath>

#include "highway_sim.hpp"

namespace drivers {

constexpr double kPi = 3.14159265358979323846;

inline double clamp1(double x) { return std::min(1.0, std::max(-1.0, x)); }

// Steering action that brings the ego onto lateral position y_target (metres, road frame):
// a heading reference proportional to the lateral error, then a proportional heading loop.
inline double steer_to(const double* o, double y_target) {
  const double ey = o[highway::obs::kEgo + 2] - y_target;
  const double psi = o[highway::obs::kHeading];
  const double psi_ref = std::clamp(-0.06 * ey, -0.12, 0.12);
  const double delta = 0.5 * (psi_ref - psi);
  return clamp1(delta / (kPi / 4));
}

// IDM on the car ahead (from the observation), desired speed v0; returns the acceleration action.
inline double idm_action(const double* o, double v0) {
  const double v = o[highway::obs::kEgo + 3];
  double a = 3 * (1 - std::pow(std::max(v, 0.0) / v0, 4));
  if (o[highway::obs::kAhead] > 0.5) {
    const double d = std::max(o[highway::obs::kAhead + 1] * highway::kXUnit, 0.1);
    const double dv = v - o[highway::obs::kAhead + 3];
    const double ds = 10 + 1.5 * v + v * dv / (2 * std::sqrt(15.0));
    a -= 3 * (ds / d) * (ds / d);
  }
  return clamp1(a / 5);
}

// Keeps its lane (the lane centre nearest to it) and follows the car ahead with IDM.
inline void lane_keeper(const double* o, double lane_width, double* act, double v0 = 28) {
  const double y_lane = std::round(o[highway::obs::kL0]) * lane_width;
  act[0] = idm_action(o, v0);
  act[1] = steer_to(o, y_lane);
}

}  // namespace drivers

namespace drivers {

// The options' ceiling: a scripted driver over the simulation's own state that does what the
// four skills would do perfectly. Longitudinally it tracks accelerate's goal (Sim::accelerate_goal
// at the config's accelerate_headway, in the lane it is in and, while changing, the lane it goes to); every
// `decide_every` steps, settled on a lane centre, it merges to the neighbour lane whose goal is
// higher by more than `gain` m/s, among the merges the initiation sets allow.
struct GoalDriver {
  double gain = 0.2;
  int decide_every = 3;
  int target_lane = -1;

  // accelerate's goal behind the car ahead in `lane`.
  double goal_in(highway::Sim& sim, int lane) const { return sim.accelerate_goal(sim.neighbours(0, lane).first); }
  // Drives one policy step; returns StepOut.
  highway::StepOut step(highway::Sim& sim, uint32_t t) {
    const highway::Vehicle& e = sim.ego();
    const double w = sim.config().lane_width;
    if (target_lane < 0 || t == 0) target_lane = e.lane;
    if (std::abs(e.y - target_lane * w) < 0.4 && t % decide_every == 0) {
      const double here = goal_in(sim, e.lane);
      double best = here + gain;
      for (uint32_t s : {highway::kMergeLeft, highway::kMergeRight}) {
        const int lane = e.lane + (s == highway::kMergeLeft ? -1 : 1);
        if (sim.skill_available(s) && goal_in(sim, lane) > best) best = goal_in(sim, lane), target_lane = lane;
      }
    }
    double goal = goal_in(sim, e.lane);
    if (e.lane != target_lane) goal = std::min(goal, goal_in(sim, target_lane));
    const double acc = 2.5 * (goal - e.speed);  // m/s^2, clipped by the action range
    const double lateral = std::clamp(target_lane * w - e.y, -3.0, 3.0);  // m/s, lateral_speed mode
    return sim.step(clamp1(acc / sim.config().acceleration_range[1]), lateral / sim.config().lateral_speed_max);
  }
};

}  // namespace drivers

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

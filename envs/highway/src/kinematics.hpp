// The kinematics stage of a simulation frame: every car moves by dt (kinematic bicycle, explicit
// Euler) and is assigned to its lanes. The loop over the cars is compiled once per CPU target
// (kinematics.cpp; see hilorl/cpu/dispatch.hpp); Sim::frame calls the selected table.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "hilorl/cpu/dispatch.hpp"
#include "vehicle.hpp"

namespace highway {

// What the stage needs of the configuration.
struct RoadGeometry {
  double lane_width;
  int32_t lanes;
  double ego_speed_lo, ego_speed_hi;  // the ego does not reverse on a highway
  // highway-env: the ego's speed range limits its acceleration (Vehicle.clip_actions) as the
  // others' +-40 m/s do; ours clamps the ego's speed to the range after every move.
  bool ego_clips_acceleration;
};

// argmin |y - lane centre|, ties to the lower index (highway-env takes the first minimum).
inline int32_t closest_lane(const RoadGeometry& road, double y) {
  const int32_t l = static_cast<int32_t>(std::ceil(y / road.lane_width - 0.5));
  return std::min(std::max(l, 0), road.lanes - 1);
}

// The lanes a car at y counts as a neighbour in: within width / 2 + 1 m of their centre.
inline uint32_t lane_mask(const RoadGeometry& road, double y) {
  uint32_t m = 0;
  const int32_t c = closest_lane(road, y);
  const double reach = road.lane_width / 2 + k::kLaneMargin;
  for (int32_t l = std::max(0, c - 1); l <= std::min(road.lanes - 1, c + 1); ++l)
    if (std::abs(y - l * road.lane_width) <= reach) m |= 1u << l;
  return m;
}

struct Kernels {
  // Move the n cars by dt, then refresh their lane and lane mask.
  void (*move_cars)(Vehicle* v, size_t n, double dt, const RoadGeometry& road);
};

// The table of a target (NULL when it is not built or this CPU does not run it), and the one in
// use (cpu::selected()).
const Kernels* kernels_for(hilorl::cpu::Target t);
const Kernels& kernels();

}  // namespace highway

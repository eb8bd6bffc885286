// The state of one car and the fixed constants of highway-env's vehicle models.
#pragma once
#include <cstdint>

namespace highway {

// highway-env constants (Vehicle, ControlledVehicle, IDMVehicle, MOBIL).
namespace k {
inline constexpr double kLength = 5.0;
inline constexpr double kWidth = 2.0;
inline constexpr double kMaxSpeed = 40.0;
inline constexpr double kMinSpeed = -40.0;
// IDM
inline constexpr double kAccMax = 6.0;
inline constexpr double kComfortAccMax = 3.0;
inline constexpr double kComfortAccMin = -5.0;
inline constexpr double kDistanceWanted = 5.0 + kLength;
inline constexpr double kTimeWanted = 1.5;
inline constexpr double kDeltaMin = 3.5, kDeltaMax = 4.5;
// MOBIL
inline constexpr double kPoliteness = 0.0;
inline constexpr double kLaneChangeMinAccGain = 0.2;
inline constexpr double kLaneChangeMaxBrakingImposed = 2.0;
inline constexpr double kLaneChangeDelay = 1.0;
// Steering controller
inline constexpr double kTauHeading = 0.2;
inline constexpr double kKpHeading = 1.0 / kTauHeading;
inline constexpr double kKpLateral = kKpHeading / 3.0;
inline constexpr double kMaxSteeringTan = 1.7320508075688772;  // tan(pi/3)
// Neighbours: a car belongs to a lane when its lateral offset is within width/2 + 1 m.
inline constexpr double kLaneMargin = 1.0;
}  // namespace k

struct Vehicle {
  double x = 0, y = 0;     // centre, m (lane i is centred at y = i * lane_width)
  double heading = 0;      // rad
  double speed = 0;        // m/s, along the heading
  double acc = 0;          // current action: acceleration, m/s^2
  double steer_tan = 0;    // current action: tan(steering angle) (the model only needs the tangent)
  double target_speed = 0; // IDM desired speed
  double delta = 4.0;      // IDM exponent, drawn per car
  double timer = 0;        // MOBIL decision timer
  double impact_x = 0, impact_y = 0;  // pending push-apart from a "will intersect" test
  double cos_h = 1, sin_h = 0;        // cos / sin of heading (derived; Sim::refresh() recomputes)
  int32_t lane = 0;        // closest lane index
  int32_t target_lane = 0; // lane the controller steers to
  uint32_t lane_mask = 0;  // lanes this car counts as a neighbour in
  uint8_t crashed = 0;
  uint8_t has_impact = 0;
  uint8_t is_ego = 0;
  uint8_t enable_lane_change = 1;
  uint8_t check_collisions = 1;
  uint8_t pad_[3] = {0, 0, 0};
};

}  // namespace highway

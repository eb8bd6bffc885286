// The kinematics stage of a frame, compiled once per CPU target: HILORL_TARGET names the
// target's namespace (cmake/hilorl_dispatch.cmake); everything but the table is local to this
// object.
#include "kinematics.hpp"

namespace highway::HILORL_TARGET {

namespace {

double clampd(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

void move(Vehicle& c, double dt, const RoadGeometry& road) {
  double acc = c.acc, st = c.steer_tan;
  if (c.crashed) st = 0, acc = -c.speed;
  if (!c.is_ego || road.ego_clips_acceleration) {
    const double hi = c.is_ego ? road.ego_speed_hi : k::kMaxSpeed, lo = c.is_ego ? road.ego_speed_lo : k::kMinSpeed;
    if (c.speed > hi)
      acc = std::min(acc, hi - c.speed);
    else if (c.speed < lo)
      acc = std::max(acc, lo - c.speed);
    // highway-env clips the held action itself: the ego keeps the clipped acceleration (and the
    // crash's zero steering) for the rest of the policy step.
    if (c.is_ego) c.acc = acc, c.steer_tan = st;
  }
  // Kinematic bicycle, explicit Euler: beta = atan(tan(delta) / 2).
  const double tb = 0.5 * st;
  const double cb = 1.0 / std::sqrt(1.0 + tb * tb), sb = tb * cb;
  const double ch = c.cos_h, sh = c.sin_h;
  c.x += c.speed * (ch * cb - sh * sb) * dt;
  c.y += c.speed * (sh * cb + ch * sb) * dt;
  if (c.has_impact) {
    c.x += c.impact_x;
    c.y += c.impact_y;
    c.impact_x = c.impact_y = 0;
    c.has_impact = 0;
    c.crashed = 1;
  }
  c.heading += c.speed * sb / (k::kLength / 2) * dt;
  c.cos_h = std::cos(c.heading);
  c.sin_h = std::sin(c.heading);
  c.speed += acc * dt;
  if (!c.is_ego)
    c.timer += dt;
  else if (!road.ego_clips_acceleration)
    c.speed = clampd(c.speed, road.ego_speed_lo, road.ego_speed_hi);
}

void move_cars(Vehicle* v, size_t n, double dt, const RoadGeometry& road) {
  for (size_t i = 0; i < n; ++i) {
    move(v[i], dt, road);
    v[i].lane = closest_lane(road, v[i].y);
    v[i].lane_mask = lane_mask(road, v[i].y);
  }
}

}  // namespace

extern const Kernels kernels;
const Kernels kernels = {&move_cars};

}  // namespace highway::HILORL_TARGET

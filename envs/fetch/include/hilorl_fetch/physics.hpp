// The physics-backend interface of the Fetch task: a handful of rigid boxes, slider joints with
// velocity motors, forces, and contact queries. It knows nothing about pick-and-place; the task
// (task.hpp) builds its scene from these calls and never learns which engine runs it.
#pragma once

#include <cstdint>
#include <memory>

namespace hilorl::fetch {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};

struct WorldParams {
  double gravity = -9.81;        // along z
  uint32_t solver_iterations = 20;
  double contact_erp = 0.2;      // fraction of penetration corrected per step
  double contact_cfm = 1e-5;     // contact softness (ODE); Bullet ignores it
};

// A box. mass == 0 makes it static (the table). Bodies are numbered in the order they are added.
struct BoxDesc {
  Vec3 half;  // half extents, m
  double mass = 0;
  Vec3 pos;
  Quat rot;
  double friction = 1.0;
  bool lock_rotation = false;  // the body translates but never turns (the palm)
};

// A prismatic joint: `child` slides along `axis` (world frame at build time, fixed in the
// parent's frame) relative to `parent`. Displacement 0 is the build pose; travel is limited to
// [lower, upper] metres.
struct SliderDesc {
  int parent = -1, child = -1;
  Vec3 axis;
  double lower = 0, upper = 0;
};

struct BodyState {
  Vec3 pos;
  Quat rot;
  Vec3 linvel, angvel;
};

class Physics {
 public:
  virtual ~Physics() = default;
  virtual const char* engine() const = 0;
  // Drop everything and start an empty world with fresh solver caches, so that the same build
  // followed by the same calls gives the same numbers (per instance, single thread).
  virtual void clear(const WorldParams& params) = 0;
  virtual int add_box(const BoxDesc& box) = 0;
  virtual int add_slider(const SliderDesc& slider) = 0;
  // Motor of slider `joint` for the next steps: drive towards `velocity` (m/s, along the axis)
  // with at most `max_force` newtons.
  virtual void set_slider_motor(int joint, double velocity, double max_force) = 0;
  // Displacement along the axis since the build pose, m, and its rate, m/s.
  virtual double slider_position(int joint) const = 0;
  // A force through the centre of mass, applied during the next step only.
  virtual void apply_force(int body, const Vec3& force) = 0;
  // Advance by dt seconds: exactly one solver step.
  virtual void step(double dt) = 0;
  virtual BodyState body(int body) const = 0;
  // Whether bodies a and b touched during the last step.
  virtual bool in_contact(int a, int b) const = 0;
};

std::unique_ptr<Physics> make_bullet_physics();
std::unique_ptr<Physics> make_ode_physics();

}  // namespace hilorl::fetch

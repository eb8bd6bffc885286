// The Fetch pick-and-place task over the Physics interface. See task.hpp and README.md.
#include "hilorl/cpp/rng.hpp"
#include "hilorl_fetch/task.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "hilorl/cpp/serial.hpp"

namespace hilorl::fetch {

using sdk::Error;

const char* const kObservationNames[obs::kDim] = {
    "grip_x", "grip_y", "grip_z", "object_x", "object_y", "object_z",
    "object_rel_x", "object_rel_y", "object_rel_z", "finger_left", "finger_right",
    "object_rot_x", "object_rot_y", "object_rot_z", "object_velp_x", "object_velp_y",
    "object_velp_z", "object_velr_x", "object_velr_y", "object_velr_z", "grip_velp_x",
    "grip_velp_y", "grip_velp_z", "finger_left_vel", "finger_right_vel", "goal_x", "goal_y",
    "goal_z", "goal_distance", "lift_height", "was_lifted"};
const char* const kActionNames[4] = {"dx", "dy", "dz", "grip"};
const char* const kObservationDocs[obs::kDim] = {
    "grip point x, m (the point between the pads, 1.25 cm above the fingertips)",
    "grip point y, m",
    "grip point z, m",
    "cube centre x, m",
    "cube centre y, m",
    "cube centre z, m",
    "cube x - grip x, m",
    "cube y - grip y, m",
    "cube z - grip z, m",
    "left finger's displacement from the centre plane, m (0 closed .. 0.05 open; holding the 5 cm cube: 0.025)",
    "right finger's displacement from the centre plane, m",
    "cube orientation, Euler x (the gym's rotations.mat2euler), rad",
    "cube orientation, Euler y, rad",
    "cube orientation, Euler z, rad",
    "(cube velocity - grip velocity) x, x 0.04",
    "(cube velocity - grip velocity) y, x 0.04",
    "(cube velocity - grip velocity) z, x 0.04",
    "cube angular velocity x, x 0.04",
    "cube angular velocity y, x 0.04",
    "cube angular velocity z, x 0.04",
    "grip velocity x, x 0.04",
    "grip velocity y, x 0.04",
    "grip velocity z, x 0.04",
    "left finger's opening rate, x 0.04",
    "right finger's opening rate, x 0.04",
    "goal x, m (the gym's desired_goal)",
    "goal y, m",
    "goal z, m",
    "|cube - goal|, m (success below distance_threshold)",
    "the task's lift height, m (constant per config)",
    "1 once the cube has been above lift_height this episode"};
const char* const kActionDocs[4] = {"the grip point's target moves by 0.05 x this in x, m per step", "the same in y", "the same in z",
                                    "each finger's opening command: 0.05 x (a + 1) / 2 m, -1 closed .. 1 fully open"};
const char* const kSkillNames[kSkillCount] = {"approach", "grab", "lift", "reach"};
const char* const kSkillDescriptions[kSkillCount] = {
    "Bring the open gripper around the cube (grip point at the cube centre, fingers open).",
    "Close the fingers on the cube until both touch it; starts with the open gripper around the cube.",
    "Raise the grasped cube above the lift height; starts with the cube grasped on the table.",
    "Carry the grasped, lifted cube to the goal; starts with the cube held above the lift height."};
const char* const kMetricNames[kMetricCount] = {"success", "distance", "grasped",
                                                "lifted",  "object_height", "error"};

namespace {

constexpr double kGravity = 9.81;
constexpr double kActionScale = 0.05;  // m of target displacement per unit action
constexpr double kMocapOmega = 60.0;   // rad/s: the PD drive's natural frequency (~17 ms lag)
constexpr double kMocapMaxForce = 150.0;
constexpr double kFingerGain = 20.0;   // 1/s: finger servo velocity per metre of error
constexpr double kFingerMaxSpeed = 0.3; // m/s
constexpr double kCouplingKp = 8000.0; // N/m: left-right coupling stiffness
constexpr double kCouplingKd = 100.0;
constexpr double kCouplingMaxForce = 300.0;
constexpr double kOpenMargin = 0.008;  // fingers this far outside the cube count as open
constexpr double kLiftMargin = 0.02;   // the lift skill is done this far above the lift height
constexpr uint32_t kBlobMagic = 0x48435446u;  // "FTCH"
constexpr uint32_t kBlobVersion = 1;

using Rng = hilorl::sdk::Rng;

double clampd(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }
bool finite3(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Gymnasium-Robotics rotations.mat2euler (the observation's object_rot), from a unit quaternion.
void quat_to_gym_euler(const Quat& q, double* e) {
  const double w = q.w, x = q.x, y = q.y, z = q.z;
  // Rotation matrix, row-major.
  const double m00 = 1 - 2 * (y * y + z * z), m01 = 2 * (x * y - w * z), m02 = 2 * (x * z + w * y);
  const double m10 = 2 * (x * y + w * z), m11 = 1 - 2 * (x * x + z * z), m12 = 2 * (y * z - w * x);
  const double m22 = 1 - 2 * (x * x + y * y);
  const double cy = std::sqrt(m22 * m22 + m12 * m12);
  if (cy > 16 * 2.220446049250313e-16) {
    e[2] = -std::atan2(m01, m00);
    e[1] = -std::atan2(-m02, cy);
    e[0] = -std::atan2(m12, m22);
  } else {
    e[2] = -std::atan2(-m10, m11);
    e[1] = -std::atan2(-m02, cy);
    e[0] = 0.0;
  }
}

}  // namespace

FetchTask::FetchTask(const TaskConfig& config, std::unique_ptr<Physics> physics)
    : cfg_(config), phys_(std::move(physics)) {
  half_ = cfg_.cube_size / 2;
  // Replay log capacity fixed up front: step never allocates.
  actions_.reserve(static_cast<size_t>(cfg_.max_episode_steps) * 4 + 4);
}

void FetchTask::build(const Vec3& grip, double finger_open, const Vec3& cube) {
  using namespace scene;
  WorldParams wp;
  wp.solver_iterations = cfg_.solver_iterations;
  phys_->clear(wp);
  BoxDesc table;
  table.half = kTableHalf;
  table.pos = kTableCentre;
  table.friction = cfg_.friction;
  phys_->add_box(table);  // kTable
  BoxDesc box;
  box.half = {half_, half_, half_};
  box.mass = cfg_.cube_mass;
  box.pos = cube;
  box.friction = cfg_.friction;
  phys_->add_box(box);  // kCube
  BoxDesc palm;
  palm.half = kPalmHalf;
  palm.mass = kPalmMass;
  palm.pos = {grip.x, grip.y, grip.z + kPalmCentreAboveGrip};
  palm.friction = cfg_.friction;
  palm.lock_rotation = true;
  phys_->add_box(palm);  // kPalm
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1.0 : -1.0;
    BoxDesc f;
    f.half = kFingerHalf;
    f.mass = kFingerMass;
    f.pos = {grip.x, grip.y + sign * (finger_open + kFingerHalf.y), grip.z + kFingerCentreAboveGrip};
    f.friction = cfg_.friction;
    phys_->add_box(f);  // kLeft, kRight
  }
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1.0 : -1.0;
    SliderDesc s;
    s.parent = kPalm;
    s.child = side == 0 ? kLeft : kRight;
    s.axis = {0, sign, 0};  // positive = opening
    s.lower = -finger_open;
    s.upper = kFingerTravel - finger_open;
    slider_[side] = phys_->add_slider(s);
    finger_build_[side] = finger_open;
  }
  touch_[0] = touch_[1] = false;
}

Vec3 FetchTask::grip() const {
  Vec3 p = phys_->body(kPalm).pos;
  p.z -= scene::kPalmCentreAboveGrip;
  return p;
}

double FetchTask::finger(int side) const {
  return finger_build_[side] + phys_->slider_position(slider_[side]);
}

bool FetchTask::grasped() const { return touch_[0] && touch_[1]; }

double FetchTask::object_goal_distance() const { return l2(phys_->body(kCube).pos, goal_); }

bool FetchTask::task_success() const {
  if (error_) return false;
  bool at_goal = object_goal_distance() < cfg_.distance_threshold;
  if (cfg_.kind == TaskKind::PickPlace) return at_goal;
  return at_goal && was_lifted_;  // the composite tasks ask for the lift first
}

double FetchTask::progress() const {
  // Stages of a pick-and-place, each worth 1: the open gripper around the cube (the approach
  // skill's done test; before it, up to 0.5 for closing in from 15 cm), the cube grasped, the
  // grasped cube raised (1 cm off the table for pick_place; for the composite tasks once it has
  // been above lift_height), then up to 1 for carrying it towards the goal (from 30 cm); success
  // is 4. A state test, not a sequence: dropping the cube loses the stages it held.
  if (error_) return 0.0;
  if (task_success()) return 4.0;
  const BodyState cube = phys_->body(kCube);
  if (grasped()) {
    const bool raised = cfg_.kind == TaskKind::PickPlace ? cube.pos.z >= scene::kTableTop + half_ + 0.01 : was_lifted_;
    if (!raised) return 2.0;
    return 3.0 + std::max(0.0, 1.0 - object_goal_distance() / 0.3);
  }
  if (skill_done(kApproach)) return 1.0;
  return 0.5 * std::max(0.0, 1.0 - l2(grip(), cube.pos) / 0.15);
}

void FetchTask::sample_layout(uint64_t seed, Vec3& cube, Vec3& goal) const {
  using namespace scene;
  Rng rng{seed ^ 0x6A09E667F3BCC909ull};
  // Object: gripper xy + U(-r, r)^2, at least 0.1 m from the gripper (as in the gym).
  double ox = 0, oy = 0;
  do {
    ox = rng.uniform(-cfg_.obj_range, cfg_.obj_range);
    oy = rng.uniform(-cfg_.obj_range, cfg_.obj_range);
  } while (std::hypot(ox, oy) < 0.1);
  cube = {kGripStart.x + ox, kGripStart.y + oy, kTableTop + half_};
  if (cfg_.kind == TaskKind::PickPlaceCorner) {
    // The far-right corner of the goal region, seen from the robot (+x far, -y right).
    goal = {kGripStart.x + cfg_.target_range, kGripStart.y - cfg_.target_range, kTableTop + half_};
    return;
  }
  // Goal: gripper start + U(-r, r)^3, z on the table, in the air with some probability; redrawn
  // while it would already count as reached.
  for (int tries = 0; tries < 100; ++tries) {
    goal.x = kGripStart.x + rng.uniform(-cfg_.target_range, cfg_.target_range);
    goal.y = kGripStart.y + rng.uniform(-cfg_.target_range, cfg_.target_range);
    rng.uniform(-cfg_.target_range, cfg_.target_range);  // the gym draws z too, then replaces it
    goal.z = kTableTop + half_;
    if (rng.uniform(0, 1) < cfg_.goal_in_air_probability) goal.z += rng.uniform(0, cfg_.goal_air_max);
    if (l2(goal, cube) > cfg_.distance_threshold) break;
  }
}

void FetchTask::start(uint32_t mode, uint64_t seed) {
  mode_ = mode;
  seed_ = seed;
  actions_.clear();
  steps_ = 0;
  error_ = false;
  was_lifted_ = false;
  Vec3 cube, goal;
  sample_layout(seed, cube, goal);
  goal_ = goal;
  Rng rng{seed ^ 0xBB67AE8584CAA73Bull};
  if (mode == 0 || mode == 1 + kApproach) {
    build(scene::kGripStart, scene::kFingerTravel, cube);
  } else {
    // Open gripper around the cube, a little off centre.
    // The grab start is as far off centre as approach hands over; the grasped starts of lift
    // and reach close on a nearly centred cube, as a finished grab leaves it. Chained starts
    // cover all that approach's done test admits (1.5 cm off in x and y, 8 mm in z).
    const bool chained = cfg_.chained_skill_starts, grab = mode == 1 + kGrab;
    const double off = grab ? (chained ? 0.015 : 0.01) : 0.004;
    const double z_lo = grab && chained ? -0.008 : 0.0, z_hi = grab && chained ? 0.008 : 0.6 * off;
    Vec3 g{cube.x + rng.uniform(-off, off), cube.y + rng.uniform(-off, off), cube.z + rng.uniform(z_lo, z_hi)};
    build(g, scene::kFingerTravel, cube);
    if (mode >= 1 + kLift) {
      const double close[4] = {0, 0, 0, -1};
      for (int i = 0; i < 5; ++i) physics_step(close), track_after_step();
    }
    // Reach starts raised (after lift); chained, for pick_place also from the table half of the
    // time: a grasped cube is where the planner hands over to it there, lifting on the way.
    const bool reach = mode == 1 + kReach;
    const bool from_table = reach && chained && cfg_.kind == TaskKind::PickPlace && rng.uniform(0.0, 1.0) < 0.5;
    if (reach && !from_table) {
      const double z_target = cfg_.lift_height + kLiftMargin + rng.uniform(0.01, 0.08);
      for (int i = 0; i < 15; ++i) {
        double a[4] = {0, 0, clampd(10 * (z_target - phys_->body(kCube).pos.z), -1, 1), -1};
        physics_step(a);
        track_after_step();
      }
    }
  }
  track_after_step();
  started_ = true;
  phi_ = progress();
}

void FetchTask::reset(uint64_t seed, double* o) {
  start(0, seed);
  observe(o);
  std::copy(o, o + obs::kDim, last_obs_.begin());
}

void FetchTask::skill_reset(uint32_t skill, uint64_t seed, double* o) {
  if (skill >= kSkillCount)
    throw Error(HLR_ERR_INVALID_ARGUMENT, "skill " + std::to_string(skill) + " out of range");
  start(1 + skill, seed);
  observe(o);
  std::copy(o, o + obs::kDim, last_obs_.begin());
}

void FetchTask::physics_step(const double* a) {
  using namespace scene;
  // Mocap-like drive: the target is the current grip point + 0.05 a[0:3], kept inside the
  // workspace (fingertips never commanded into the table); a PD force with gravity
  // compensation pulls the dynamic palm towards it during the 20 substeps.
  const Vec3 g = grip();
  const Vec3 target{clampd(g.x + kActionScale * a[0], 1.0, 1.6), clampd(g.y + kActionScale * a[1], 0.35, 1.15),
                    clampd(g.z + kActionScale * a[2], kTableTop + (kFingerHalf.z - kFingerCentreAboveGrip) + 0.001, 1.0)};
  const double finger_target = kFingerTravel * 0.5 * (a[3] + 1.0);
  touch_[0] = touch_[1] = false;
  const double mass = kPalmMass + 2 * kFingerMass;
  const double kp = mass * kMocapOmega * kMocapOmega, kd = 2 * mass * kMocapOmega;
  for (uint32_t s = 0; s < cfg_.substeps; ++s) {
    const BodyState palm = phys_->body(kPalm);
    const Vec3 p{palm.pos.x, palm.pos.y, palm.pos.z - kPalmCentreAboveGrip};
    Vec3 f{kp * (target.x - p.x) - kd * palm.linvel.x, kp * (target.y - p.y) - kd * palm.linvel.y,
           kp * (target.z - p.z) - kd * palm.linvel.z + mass * kGravity};
    f.x = clampd(f.x, -kMocapMaxForce, kMocapMaxForce);
    f.y = clampd(f.y, -kMocapMaxForce, kMocapMaxForce);
    f.z = clampd(f.z, -kMocapMaxForce, kMocapMaxForce);
    // Fingers: a symmetric parallel gripper. Each slider's velocity motor servoes the opening
    // to the command with its force capped at finger_force (so a closed grasp squeezes with
    // exactly that force); a stiff coupling spring between the fingers and the palm keeps the
    // pair centred (as a rack-and-pinion would), so a squeezed cube cannot slide sideways.
    const BodyState lf = phys_->body(kLeft), rf = phys_->body(kRight);
    const double dl = finger(0), dr = finger(1);
    const double vl = lf.linvel.y - palm.linvel.y, vr = -(rf.linvel.y - palm.linvel.y);
    for (int side = 0; side < 2; ++side) {
      const double v = clampd(kFingerGain * (finger_target - (side == 0 ? dl : dr)), -kFingerMaxSpeed, kFingerMaxSpeed);
      phys_->set_slider_motor(slider_[side], v, cfg_.finger_force);
    }
    const double diff = 0.5 * (dl - dr), vdiff = 0.5 * (vl - vr);
    const double fc = clampd(-kCouplingKp * diff - kCouplingKd * vdiff, -kCouplingMaxForce, kCouplingMaxForce);
    phys_->apply_force(kLeft, {0, fc, 0});
    phys_->apply_force(kRight, {0, fc, 0});
    f.y -= 2 * fc;
    phys_->apply_force(kPalm, f);
    phys_->step(cfg_.timestep);
    // A squeezed contact flickers at solver level; a finger touches the cube if it did in any
    // of the last five substeps (10 ms) of the env step.
    if (s + 5 >= cfg_.substeps) {
      touch_[0] = touch_[0] || phys_->in_contact(kLeft, kCube);
      touch_[1] = touch_[1] || phys_->in_contact(kRight, kCube);
    }
  }
}

bool FetchTask::sim_ok() const {
  for (int b = kCube; b <= kRight; ++b) {
    BodyState s = phys_->body(b);
    if (!finite3(s.pos) || !finite3(s.linvel) || !finite3(s.angvel)) return false;
    if (std::abs(s.pos.x - 1.3) > 1.0 || std::abs(s.pos.y - 0.75) > 1.0 || s.pos.z > 2.0) return false;
  }
  // The cube fell off the table: the episode cannot go on.
  return phys_->body(kCube).pos.z > scene::kTableTop - 0.1;
}

void FetchTask::track_after_step() {
  if (!sim_ok()) {
    error_ = true;
    return;
  }
  if (phys_->body(kCube).pos.z > cfg_.lift_height) was_lifted_ = true;
}

void FetchTask::observe(double* o) const {
  const double dt = cfg_.timestep * cfg_.substeps;
  const BodyState palm = phys_->body(kPalm), cube = phys_->body(kCube);
  const BodyState left = phys_->body(kLeft), right = phys_->body(kRight);
  const Vec3 g = grip();
  o[0] = g.x, o[1] = g.y, o[2] = g.z;
  o[3] = cube.pos.x, o[4] = cube.pos.y, o[5] = cube.pos.z;
  o[6] = cube.pos.x - g.x, o[7] = cube.pos.y - g.y, o[8] = cube.pos.z - g.z;
  // Within the declared bounds whatever the solver does (see kFingerObsMargin); the clamp only
  // guards against configs that push harder than measured, so the usual numbers are unchanged.
  constexpr double lo = -scene::kFingerObsMargin, hi = scene::kFingerTravel + scene::kFingerObsMargin;
  o[9] = clampd(finger(0), lo, hi), o[10] = clampd(finger(1), lo, hi);
  quat_to_gym_euler(cube.rot, o + 11);
  o[14] = (cube.linvel.x - palm.linvel.x) * dt, o[15] = (cube.linvel.y - palm.linvel.y) * dt,
  o[16] = (cube.linvel.z - palm.linvel.z) * dt;
  o[17] = cube.angvel.x * dt, o[18] = cube.angvel.y * dt, o[19] = cube.angvel.z * dt;
  o[20] = palm.linvel.x * dt, o[21] = palm.linvel.y * dt, o[22] = palm.linvel.z * dt;
  o[23] = (left.linvel.y - palm.linvel.y) * dt;
  o[24] = -(right.linvel.y - palm.linvel.y) * dt;
  o[25] = goal_.x, o[26] = goal_.y, o[27] = goal_.z;
  o[28] = l2(cube.pos, goal_);
  o[29] = cfg_.lift_height;
  o[30] = was_lifted_ ? 1.0 : 0.0;
}

StepOutcome FetchTask::step(const double* action, double* o) {
  if (!started_) throw Error(HLR_ERR_STATE, "step before reset");
  if (actions_.size() + 4 <= actions_.capacity()) actions_.insert(actions_.end(), action, action + 4);
  const uint32_t steps_before = steps_++;
  physics_step(action);
  track_after_step();
  StepOutcome out;
  if (error_) {
    // A blown-up or lost simulation ends the episode with the error metric set; the learner
    // sees the last finite observation, never NaN.
    std::copy(last_obs_.begin(), last_obs_.end(), o);
    // The worst per-step reward (-1 for sparse and progress; dense costs are below 1 m) for this
    // step and every step left: in the gym a lost cube keeps failing until truncation, and
    // ending the episode early must not beat running out the clock.
    out.reward = -static_cast<double>(cfg_.max_episode_steps > steps_before ? cfg_.max_episode_steps - steps_before : 1u);
    // A lost cube loses the progress made (the terminal potential is 0).
    if (cfg_.reward == RewardKind::Progress) out.reward -= cfg_.progress_scale * phi_, phi_ = 0;
    out.terminated = true;
    return out;
  }
  observe(o);
  std::copy(o, o + obs::kDim, last_obs_.begin());
  const bool ok = task_success();
  if (cfg_.reward == RewardKind::Dense) {
    double r = -object_goal_distance();
    if (cfg_.kind != TaskKind::PickPlace && !was_lifted_)
      r -= std::max(0.0, cfg_.lift_height - phys_->body(kCube).pos.z);
    out.reward = r;
  } else {
    out.reward = ok ? 0.0 : -1.0;
    if (cfg_.reward == RewardKind::Progress) {
      // Potential-based shaping (Ng, Harada & Russell 1999, gamma = 1): over an episode the
      // bonuses sum to scale * (Phi(end) - Phi(start)), so cycling (grab, drop, grab) earns
      // nothing and the sparse objective's optimal policies stay optimal.
      const double phi = progress();
      out.reward += cfg_.progress_scale * (phi - phi_);
      phi_ = phi;
    }
  }
  out.terminated = ok && cfg_.terminate_on_success;
  return out;
}

void FetchTask::metrics(double* out) const {
  if (!started_) {
    std::fill(out, out + kMetricCount, 0.0);  // no episode yet
    return;
  }
  const BodyState cube = phys_->body(kCube);
  out[kSuccess] = task_success() ? 1.0 : 0.0;
  out[kDistance] = error_ ? last_obs_[obs::kGoalDistance] : object_goal_distance();
  out[kGrasped] = !error_ && grasped() ? 1.0 : 0.0;
  out[kLifted] = !error_ && cube.pos.z > cfg_.lift_height ? 1.0 : 0.0;
  out[kObjectHeight] = error_ ? last_obs_[obs::kObject + 2] - scene::kTableTop : cube.pos.z - scene::kTableTop;
  out[kError] = error_ ? 1.0 : 0.0;
}

bool FetchTask::skill_precondition(uint32_t skill) const {
  const BodyState cube = phys_->body(kCube);
  const Vec3 g = grip();
  const double open = half_ + kOpenMargin;
  const bool on_table = std::abs(cube.pos.z - (scene::kTableTop + half_)) < 0.005;
  const bool fingers_open = finger(0) >= open && finger(1) >= open;
  switch (skill) {
    case kApproach:
      return on_table && fingers_open && !grasped() && std::hypot(cube.pos.x - g.x, cube.pos.y - g.y) >= 0.1;
    case kGrab:
      return on_table && fingers_open && std::abs(cube.pos.x - g.x) <= 0.01 && std::abs(cube.pos.y - g.y) <= 0.01 &&
             cube.pos.z - g.z <= 0.0 && cube.pos.z - g.z >= -0.006;
    case kLift:
      return on_table && grasped() && cube.pos.z < cfg_.lift_height;
    case kReach:
      return grasped() && cube.pos.z >= cfg_.lift_height + kLiftMargin &&
             object_goal_distance() > cfg_.distance_threshold;
    default:
      return false;
  }
}

bool FetchTask::holding() const {
  if (error_) return false;
  const BodyState cube = phys_->body(kCube);
  const Vec3 g = grip();
  const bool closed_in = finger(0) < half_ + kOpenMargin && finger(1) < half_ + kOpenMargin;
  const bool on_something = finger(0) + finger(1) > half_;  // not closed on nothing
  return closed_in && on_something && std::abs(cube.pos.x - g.x) < half_ && std::abs(cube.pos.y - g.y) < half_ &&
         std::abs(cube.pos.z - g.z) < half_;
}

void FetchTask::skill_available(bool out[kSkillCount]) const {
  const BodyState cube = phys_->body(kCube);
  const Vec3 g = grip();
  const bool held = holding();
  // Re-approaching opens the fingers: not while holding.
  out[kApproach] = !held;
  // The open gripper around the cube (approach's done test, with some slack).
  out[kGrab] = !held && finger(0) >= half_ + kOpenMargin && finger(1) >= half_ + kOpenMargin &&
               std::abs(cube.pos.x - g.x) < 0.02 && std::abs(cube.pos.y - g.y) < 0.02 && std::abs(cube.pos.z - g.z) < 0.015;
  out[kLift] = held && cube.pos.z < cfg_.lift_height + kLiftMargin;
  // The composite tasks carry only a cube that has been lifted.
  out[kReach] = held && (cfg_.kind == TaskKind::PickPlace || was_lifted_);
}

bool FetchTask::skill_done(uint32_t skill) const {
  if (error_) return false;
  const BodyState cube = phys_->body(kCube);
  const Vec3 g = grip();
  switch (skill) {
    case kApproach:  // the open pads level with the cube centre, at most 1.5 cm off in x and y
      return std::abs(cube.pos.x - g.x) < 0.015 && std::abs(cube.pos.y - g.y) < 0.015 &&
             std::abs(cube.pos.z - g.z) < 0.008 && finger(0) >= half_ + kOpenMargin && finger(1) >= half_ + kOpenMargin;
    case kGrab:
      return grasped() && l2(g, cube.pos) < 0.02;
    case kLift:
      return grasped() && cube.pos.z >= cfg_.lift_height + kLiftMargin;
    case kReach:
      return object_goal_distance() < cfg_.distance_threshold;
    default:
      return false;
  }
}

void FetchTask::skill_status(uint32_t skill, double* reward, uint32_t* done) const {
  if (skill >= kSkillCount)
    throw Error(HLR_ERR_INVALID_ARGUMENT, "skill " + std::to_string(skill) + " out of range");
  if (!started_) throw Error(HLR_ERR_STATE, "skill_status before reset");
  const BodyState cube = phys_->body(kCube);
  const Vec3 g = grip();
  const double grip_obj = l2(g, cube.pos);
  const double held = grasped() ? 0.0 : 1.0;
  double cost = 0;
  // Dense costs in metres, scaled by 10: every skill sees rewards in about [-3, 0].
  switch (skill) {
    case kApproach:
      cost = grip_obj + 0.5 * std::max(0.0, half_ + kOpenMargin - std::min(finger(0), finger(1)));
      break;
    case kGrab:
      cost = grip_obj + std::abs(finger(0) - half_) + std::abs(finger(1) - half_) + 0.02 * held;
      break;
    case kLift:
      cost = std::max(0.0, cfg_.lift_height + kLiftMargin + 0.01 - cube.pos.z) +
             std::hypot(cube.pos.x - g.x, cube.pos.y - g.y) + 0.05 * held;
      break;
    case kReach:
      cost = object_goal_distance() + (object_goal_distance() > cfg_.distance_threshold ? 0.05 * held : 0.0);
      break;
  }
  if (error_) cost = 0.3;
  *reward = -10.0 * cost;
  *done = skill_done(skill) ? 1u : 0u;
}

std::vector<uint8_t> FetchTask::save() const {
  if (!started_) throw Error(HLR_ERR_STATE, "save_state before reset");
  sdk::Writer w;
  w.put(kBlobMagic);
  w.put(kBlobVersion);
  w.put_string(phys_->engine());
  w.put(cfg_.fingerprint);
  w.put(mode_);
  w.put(seed_);
  w.put_vector(actions_);
  return w.bytes;
}

void FetchTask::restore(const uint8_t* data, uint64_t size) {
  sdk::Reader r(data, size, "fetch state blob");
  r.expect_magic(kBlobMagic, kBlobVersion);
  std::string engine = r.get_string();
  if (engine != phys_->engine())
    r.fail("saved by the " + engine + " engine, this environment runs " + phys_->engine());
  if (r.get<uint64_t>() != cfg_.fingerprint) r.fail("saved with a different configuration");
  uint32_t mode = r.get<uint32_t>();
  uint64_t seed = r.get<uint64_t>();
  std::vector<double> actions = r.get_vector<double>(static_cast<uint64_t>(cfg_.max_episode_steps) * 4);
  r.expect_end();
  if (mode > kSkillCount || actions.size() % 4 != 0) r.fail("bad start mode or action log");
  for (double a : actions)
    if (!std::isfinite(a) || a < -1 || a > 1) r.fail("action log holds a value outside [-1, 1]");
  // Replay: the world is rebuilt from scratch, so the same calls give the same state.
  double o[obs::kDim];
  start(mode, seed);
  observe(o);
  std::copy(o, o + obs::kDim, last_obs_.begin());
  for (size_t i = 0; i < actions.size(); i += 4) {
    step(actions.data() + i, o);
    if (error_) break;
  }
}

std::string FetchTask::default_predicates_json() const {
  // The paper's Table 9: |x0-x1|, |y0-y1|, |z0-z1| (arm vs object) and the finger displacements
  // |d0|, |d1| binned at {0, 0.002, ..., 0.02, 0.026, 1} (P0..P59); the object's height against
  // the lift height (P60 lower, P61 higher); the object at the goal (within the success radius
  // first, then not).
  const std::string edges = "[0, 0.002, 0.004, 0.006, 0.008, 0.01, 0.012, 0.014, 0.016, 0.018, 0.02, 0.026, 1]";
  std::ostringstream s;
  s.precision(10);
  // The finger bins are the table's for the gym's cube (half-size 0.025), moved with the cube's
  // surface: a finger on another cube falls in the bin it would on that one (holding is 2.0-2.6 cm
  // from the centre for the 5 cm cube, 1.0-1.6 cm for a 3 cm one), so a planner trained on one
  // cube size reads "holding" on another. For the 5 cm cube the shift is exactly 0.
  const double shift = half_ - 0.025;
  std::ostringstream f;
  f.precision(10);
  f << "[" << std::min(0.0, shift);  // every |d| >= 0 stays inside the first bin
  for (double e : {0.002, 0.004, 0.006, 0.008, 0.01, 0.012, 0.014, 0.016, 0.018, 0.02, 0.026}) f << ", " << e + shift;
  f << ", 1]";
  const std::string finger_edges = f.str();
  s << "{\"predicates\": [\n"
    << "  {\"name\": \"arm_object_dx\", \"transform\": \"x-y\", \"features\": [\"grip_x\", \"object_x\"], \"abs\": true, \"edges\": " << edges << "},\n"
    << "  {\"name\": \"arm_object_dy\", \"transform\": \"x-y\", \"features\": [\"grip_y\", \"object_y\"], \"abs\": true, \"edges\": " << edges << "},\n"
    << "  {\"name\": \"arm_object_dz\", \"transform\": \"x-y\", \"features\": [\"grip_z\", \"object_z\"], \"abs\": true, \"edges\": " << edges << "},\n"
    << "  {\"name\": \"finger_left\", \"transform\": \"x\", \"features\": [\"finger_left\"], \"abs\": true, \"edges\": " << finger_edges << "},\n"
    << "  {\"name\": \"finger_right\", \"transform\": \"x\", \"features\": [\"finger_right\"], \"abs\": true, \"edges\": " << finger_edges << "},\n"
    << "  {\"name\": \"object_above_lift_height\", \"transform\": \"x-y\", \"features\": [\"object_z\", \"lift_height\"], \"edges\": [\"-inf\", 0, \"inf\"]},\n"
    << "  {\"name\": \"object_goal_distance\", \"transform\": \"x\", \"features\": [\"goal_distance\"], \"edges\": [0, "
    << cfg_.distance_threshold << ", \"inf\"]}\n"
    << "]}";
  return s.str();
}

std::string FetchTask::render_svg() const {
  if (!started_) throw Error(HLR_ERR_STATE, "render before reset");
  // Two orthographic views, 1 px = 1 mm: top (x right, y up) and side (x right, z up).
  std::ostringstream s;
  s.precision(5);
  const double ox = 1.0, oy = 0.35, oz = 0.0;
  auto rect = [&](double cx, double cy, double hx, double hy, double y_flip_base, double y_origin,
                  const char* fill) {
    s << "<rect x=\"" << (cx - hx - ox) * 1000 << "\" y=\"" << y_flip_base - (cy + hy - y_origin) * 1000
      << "\" width=\"" << 2 * hx * 1000 << "\" height=\"" << 2 * hy * 1000 << "\" fill=\"" << fill << "\"/>\n";
  };
  const double top_h = 800, side_base = 800 + 1000;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"600\" height=\"1800\" viewBox=\"0 0 600 1800\">\n";
  const BodyState cube = phys_->body(kCube), palm = phys_->body(kPalm);
  const BodyState l = phys_->body(kLeft), r = phys_->body(kRight);
  using namespace scene;
  rect(kTableCentre.x, kTableCentre.y, kTableHalf.x, kTableHalf.y, top_h, oy, "#c8b89a");
  rect(goal_.x, goal_.y, cfg_.distance_threshold, cfg_.distance_threshold, top_h, oy, "#f4a0a0");
  rect(cube.pos.x, cube.pos.y, half_, half_, top_h, oy, "#3070d0");
  rect(palm.pos.x, palm.pos.y, kPalmHalf.x, kPalmHalf.y, top_h, oy, "#555555");
  rect(l.pos.x, l.pos.y, kFingerHalf.x, kFingerHalf.y, top_h, oy, "#222222");
  rect(r.pos.x, r.pos.y, kFingerHalf.x, kFingerHalf.y, top_h, oy, "#222222");
  rect(kTableCentre.x, kTableCentre.z, kTableHalf.x, kTableHalf.z, side_base, oz, "#c8b89a");
  rect(goal_.x, goal_.z, cfg_.distance_threshold, cfg_.distance_threshold, side_base, oz, "#f4a0a0");
  rect(cube.pos.x, cube.pos.z, half_, half_, side_base, oz, "#3070d0");
  rect(palm.pos.x, palm.pos.z, kPalmHalf.x, kPalmHalf.z, side_base, oz, "#555555");
  rect(l.pos.x, l.pos.z, kFingerHalf.x, kFingerHalf.z, side_base, oz, "#222222");
  s << "</svg>\n";
  return s.str();
}

}  // namespace hilorl::fetch

// The Fetch pick-and-place task (after Gymnasium-Robotics FetchPickAndPlace), written once over
// the Physics interface: scene, 31-dim observation (the gym's 25 + goal and task features),
// 4-dim action, goal sampling, rewards, success, the four skills and save / restore.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hilorl_fetch/physics.hpp"

namespace hilorl::fetch {

enum class TaskKind : uint32_t { PickPlace = 0, PickPlaceCorner = 1, PickLiftPlace = 2 };
enum class RewardKind : uint32_t { Sparse = 0, Dense = 1, Progress = 2 };

struct TaskConfig {
  TaskKind kind = TaskKind::PickPlace;
  double cube_size = 0.05;          // side length, m (the gym's cube: half-size 0.025)
  double cube_mass = 2.0;           // kg (the gym's object mass)
  uint32_t max_episode_steps = 50;  // resolved (the config's 0 means the task default)
  double lift_height = 0.45;        // object z (world, m) that counts as lifted (paper: 0.45)
  double distance_threshold = 0.05; // success radius, m
  double target_range = 0.15;       // goal xy(z) offset range around the gripper start, m
  double obj_range = 0.15;          // object xy offset range, m
  double goal_in_air_probability = 0.5;
  double goal_air_max = 0.45;       // goal lifted by U(0, this) when in the air, m
  double finger_force = 120.0;      // force cap of each finger motor, N
  double friction = 1.0;            // Coulomb coefficient of the finger pads, cube and table
  uint32_t solver_iterations = 8;
  uint32_t substeps = 20;           // physics steps per env step
  double timestep = 0.002;          // s
  // sparse: -1 until success, 0 at success (the gym's); dense: -distance; progress: sparse plus
  // potential-based shaping scale * (Phi(s') - Phi(s)) over the task progress Phi (README).
  RewardKind reward = RewardKind::Sparse;
  double progress_scale = 5.0;
  bool terminate_on_success = true;
  // The options' initiation sets (skill_available): where each skill may start (README).
  bool initiation_sets = false;
  // Each skill's start states cover the hand-over of the skill before it (README).
  bool chained_skill_starts = false;
  uint64_t fingerprint = 0;         // hash of the resolved config (save blobs carry it)
};

// Observation layout (units: m, rad, and per-step displacements = velocity * 0.04 s).
namespace obs {
inline constexpr uint32_t kGrip = 0, kObject = 3, kRel = 6, kFingerLeft = 9, kFingerRight = 10,
                          kObjectRot = 11, kObjectVelp = 14, kObjectVelr = 17, kGripVelp = 20,
                          kFingerLeftVel = 23, kFingerRightVel = 24, kGoal = 25, kGoalDistance = 28,
                          kLiftHeight = 29, kWasLifted = 30, kDim = 31;
}
extern const char* const kObservationNames[obs::kDim];
extern const char* const kActionNames[4];
extern const char* const kObservationDocs[obs::kDim];  // one line per feature, for people
extern const char* const kActionDocs[4];

enum Skill : uint32_t { kApproach = 0, kGrab = 1, kLift = 2, kReach = 3, kSkillCount = 4 };
extern const char* const kSkillNames[kSkillCount];
extern const char* const kSkillDescriptions[kSkillCount];

enum Metric : uint32_t { kSuccess = 0, kDistance, kGrasped, kLifted, kObjectHeight, kError, kMetricCount };
extern const char* const kMetricNames[kMetricCount];

// Scene constants shared with tests and the scripted controller.
namespace scene {
inline constexpr double kTableTop = 0.4;
inline constexpr Vec3 kTableCentre{1.3, 0.75, 0.2}, kTableHalf{0.25, 0.35, 0.2};
inline constexpr Vec3 kGripStart{1.342, 0.749, 0.555};
inline constexpr double kFingerTravel = 0.05;        // each finger: 0 (closed) .. 0.05 m
// The solver holds a finger at its stops only up to a small error (measured under bang-bang
// commands: Bullet 2e-4 m, ODE 1.1e-3 m past a stop), so the observed opening is declared over
// the travel widened by this margin, and clamped to it.
inline constexpr double kFingerObsMargin = 0.005;
inline constexpr Vec3 kFingerHalf{0.02, 0.005, 0.03};  // pads 4 cm wide, 2.5 cm below the palm gap
inline constexpr double kFingerCentreAboveGrip = 0.0175;  // fingertips 1.25 cm below the grip point
inline constexpr Vec3 kPalmHalf{0.025, 0.065, 0.01};
inline constexpr double kPalmCentreAboveGrip = 0.0575;
// Heavy fingers keep the mass ratios of the palm-finger-cube chain small, so the iterative
// solvers converge in few iterations.
inline constexpr double kPalmMass = 1.0, kFingerMass = 0.4;
}  // namespace scene

struct StepOutcome {
  double reward = 0;
  bool terminated = false;
};

class FetchTask {
 public:
  FetchTask(const TaskConfig& config, std::unique_ptr<Physics> physics);
  const TaskConfig& config() const { return cfg_; }
  const char* engine() const { return phys_->engine(); }

  void reset(uint64_t seed, double* obs);
  void skill_reset(uint32_t skill, uint64_t seed, double* obs);
  // `action` is finite and within [-1, 1]^4.
  StepOutcome step(const double* action, double* obs);
  void metrics(double* out) const;
  void skill_status(uint32_t skill, double* reward, uint32_t* done) const;
  // Whether the start state of `skill` holds now (tests and the skill samplers use it).
  bool skill_precondition(uint32_t skill) const;
  bool skill_done(uint32_t skill) const;
  // The initiation sets (the options framework's I): out[k] = whether skill k may start now.
  // Looser than skill_precondition (a start state to train from), and covering every state.
  void skill_available(bool out[kSkillCount]) const;
  // The fingers closed on the cube between them: a geometric test that, unlike grasped()'s
  // contacts, does not flicker while the cube is squeezed.
  bool holding() const;

  // The state as (start mode, seed, actions since): restore replays it, which is bit-exact on
  // every engine because a reset rebuilds the world from scratch.
  std::vector<uint8_t> save() const;
  void restore(const uint8_t* data, uint64_t size);
  std::string render_svg() const;
  std::string default_predicates_json() const;

  // Current quantities (valid after reset).
  const Vec3& goal() const { return goal_; }
  Vec3 grip() const;
  BodyState object() const { return phys_->body(kCube); }
  double finger(int side) const;  // displacement of finger 0 (left, +y) or 1 (right, -y)
  bool grasped() const;
  bool task_success() const;
  // The task progress Phi in [0, 4] that the "progress" reward shapes with (README).
  double progress() const;

 private:
  enum Body : int { kTable = 0, kCube = 1, kPalm = 2, kLeft = 3, kRight = 4 };
  void build(const Vec3& grip, double finger_open, const Vec3& cube);
  void start(uint32_t mode, uint64_t seed);  // mode 0 = reset, 1 + k = skill k
  void physics_step(const double* action);   // one env step: 20 substeps
  void observe(double* obs) const;
  void sample_layout(uint64_t seed, Vec3& cube, Vec3& goal) const;
  bool sim_ok() const;
  double object_goal_distance() const;
  void track_after_step();

  TaskConfig cfg_;
  std::unique_ptr<Physics> phys_;
  double half_ = 0.025;
  double finger_build_[2] = {0, 0};
  int slider_[2] = {0, 0};
  Vec3 goal_{};
  bool was_lifted_ = false;
  uint32_t steps_ = 0;  // env steps since the start
  double phi_ = 0;  // progress() after the last step (the "progress" reward's previous potential)
  bool touch_[2] = {false, false};  // finger-cube contact during the last substeps of the step
  bool error_ = false;
  bool started_ = false;
  std::array<double, obs::kDim> last_obs_{};
  // Replay log for save / restore.
  uint32_t mode_ = 0;
  uint64_t seed_ = 0;
  std::vector<double> actions_;
};

// Observation helpers shared by predicates and controllers.
inline double l2(const Vec3& a, const Vec3& b) {
  double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

}  // namespace hilorl::fetch

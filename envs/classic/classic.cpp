// hilorl_classic.so: small test environments.
//  env.pendulum — Gymnasium's Pendulum-v1 (swing up and hold a frictionless pendulum).
//  env.reach    — move a point in the plane to a goal; DDPG learns it in a few thousand steps.
#include <cmath>
#include <cstring>

#include "hilorl/cpp/plugin.hpp"
#include "hilorl/nn/nn.hpp"

namespace {

using namespace hilorl;
using sdk::Error;

constexpr double kPi = 3.14159265358979323846;

// State blobs: a 4-byte tag naming the environment, the doubles, an FNV-1a checksum, so that a
// foreign or corrupted blob of the right size is rejected rather than restored.
template <size_t N>
std::vector<uint8_t> pack(uint32_t tag, const double (&v)[N]) {
  std::vector<uint8_t> b(4 + sizeof(v) + 8);
  std::memcpy(b.data(), &tag, 4);
  std::memcpy(b.data() + 4, v, sizeof(v));
  const uint64_t h = sdk::fnv1a(b.data(), 4 + sizeof(v));
  std::memcpy(b.data() + 4 + sizeof(v), &h, 8);
  return b;
}
template <size_t N>
void unpack(uint32_t tag, double (&v)[N], const uint8_t* data, uint64_t size, const char* who) {
  if (size != 4 + sizeof(v) + 8)
    throw Error(HLR_ERR_CORRUPT, std::string(who) + ": state blob has " + std::to_string(size) +
                                     " bytes, expected " + std::to_string(4 + sizeof(v) + 8));
  uint32_t t;
  uint64_t h;
  std::memcpy(&t, data, 4);
  std::memcpy(&h, data + 4 + sizeof(v), 8);
  if (t != tag) throw Error(HLR_ERR_CORRUPT, std::string(who) + ": not a state blob of this environment");
  if (h != sdk::fnv1a(data, 4 + sizeof(v))) throw Error(HLR_ERR_CORRUPT, std::string(who) + ": state blob checksum mismatch");
  double tmp[N];
  std::memcpy(tmp, data + 4, sizeof(v));
  for (double x : tmp)
    if (!std::isfinite(x)) throw Error(HLR_ERR_CORRUPT, std::string(who) + ": state blob holds a non-finite value");
  std::memcpy(v, tmp, sizeof(v));
}

constexpr uint32_t kPendulumTag = 0x444e4550;  // "PEND"
constexpr uint32_t kReachTag = 0x48434552;     // "REAC"

// ---------------------------------------------------------------- Pendulum-v1
constexpr const char* kPendulumDefaults = R"({"max_episode_steps": 200, "g": 10.0})";

class Pendulum : public sdk::Env {
 public:
  Pendulum(const sdk::Config& cfg, sdk::Host) {
    steps_ = cfg.get<uint32_t>("max_episode_steps");
    g_ = cfg.get<double>("g");
    sdk::require(steps_ > 0, HLR_ERR_INVALID_ARGUMENT, "env.pendulum.max_episode_steps must be > 0");
    sdk::require(std::isfinite(g_) && g_ >= 0, HLR_ERR_INVALID_ARGUMENT, "env.pendulum.g must be finite and >= 0");
  }
  sdk::EnvSpec spec() const override {
    sdk::EnvSpec s;
    s.observation = sdk::Box({-1, -1, -kMaxSpeed}, {1, 1, kMaxSpeed}, {"cos_theta", "sin_theta", "theta_dot"});
    s.observation.docs = {"cos of the angle from upright", "sin of the angle from upright", "angular velocity, rad/s"};
    s.action = sdk::Box({-kMaxTorque}, {kMaxTorque}, {"torque"});
    s.action.docs = {"torque at the pivot"};
    s.max_episode_steps = steps_;
    s.can_save = true;
    s.metric_names = {"abs_angle"};
    return s;
  }
  void reset(uint64_t seed, double* obs) override {
    nn::Rng rng(seed);
    st_[0] = rng.uniform(-kPi, kPi);
    st_[1] = rng.uniform(-1.0, 1.0);
    observe(obs);
  }
  sdk::StepResult step(const double* action, double* obs) override {
    const double u = action[0];  // already clipped to [-2, 2] by the adapter
    double& th = st_[0];
    double& thdot = st_[1];
    const double a = angle_normalize(th);
    const double cost = a * a + 0.1 * thdot * thdot + 0.001 * u * u;
    // Gymnasium's semi-implicit Euler: speed first, then the angle with the new speed.
    thdot += (3.0 * g_ / (2.0 * kL) * std::sin(th) + 3.0 / (kM * kL * kL) * u) * kDt;
    thdot = std::clamp(thdot, -kMaxSpeed, kMaxSpeed);
    th += thdot * kDt;
    observe(obs);
    return {-cost, false, false};
  }
  void metrics(double* out) const override { out[0] = std::abs(angle_normalize(st_[0])); }
  std::vector<uint8_t> save_state() const override { return pack(kPendulumTag, st_); }
  void restore_state(const uint8_t* d, uint64_t n) override { unpack(kPendulumTag, st_, d, n, "env.pendulum"); }

 private:
  static constexpr double kMaxSpeed = 8, kMaxTorque = 2, kDt = 0.05, kM = 1, kL = 1;
  static double angle_normalize(double x) { return std::fmod(std::fmod(x + kPi, 2 * kPi) + 2 * kPi, 2 * kPi) - kPi; }
  void observe(double* obs) const {
    obs[0] = std::cos(st_[0]);
    obs[1] = std::sin(st_[0]);
    obs[2] = st_[1];
  }
  uint32_t steps_;
  double g_;
  double st_[2] = {0, 0};  // theta, theta_dot
};

// ---------------------------------------------------------------- point reach
constexpr const char* kReachDefaults =
    R"({"max_episode_steps": 50, "step_size": 0.1, "goal_radius": 0.1})";

class Reach : public sdk::Env {
 public:
  Reach(const sdk::Config& cfg, sdk::Host) {
    steps_ = cfg.get<uint32_t>("max_episode_steps");
    step_ = cfg.get<double>("step_size");
    radius_ = cfg.get<double>("goal_radius");
    sdk::require(steps_ > 0, HLR_ERR_INVALID_ARGUMENT, "env.reach.max_episode_steps must be > 0");
    sdk::require(step_ > 0 && step_ <= 1, HLR_ERR_INVALID_ARGUMENT, "env.reach.step_size must be in (0, 1]");
    sdk::require(radius_ > 0 && radius_ < 1, HLR_ERR_INVALID_ARGUMENT, "env.reach.goal_radius must be in (0, 1)");
  }
  sdk::EnvSpec spec() const override {
    sdk::EnvSpec s;
    s.observation = sdk::Box({-1, -1, -1, -1}, {1, 1, 1, 1}, {"x", "y", "goal_x", "goal_y"});
    s.observation.docs = {"the point's x", "the point's y", "the goal's x", "the goal's y"};
    s.action = sdk::Box({-1, -1}, {1, 1}, {"vx", "vy"});
    s.action.docs = {"the point moves by step_size x this in x per step", "the same in y"};
    s.max_episode_steps = steps_;
    s.can_save = true;
    s.metric_names = {"success", "distance"};
    s.success_metric = "success";
    return s;
  }
  void reset(uint64_t seed, double* obs) override {
    nn::Rng rng(seed);
    // Start and goal at least 0.5 apart so that every episode needs several steps.
    do
      for (double& v : st_) v = rng.uniform(-0.9, 0.9);
    while (distance() < 0.5);
    success_ = 0;
    observe(obs);
  }
  sdk::StepResult step(const double* action, double* obs) override {
    st_[0] = std::clamp(st_[0] + step_ * action[0], -1.0, 1.0);
    st_[1] = std::clamp(st_[1] + step_ * action[1], -1.0, 1.0);
    observe(obs);
    const double d = distance();
    success_ = d < radius_ ? 1.0 : 0.0;
    return {-d, d < radius_, false};
  }
  void metrics(double* out) const override {
    out[0] = success_;
    out[1] = distance();
  }
  std::vector<uint8_t> save_state() const override {
    double all[5] = {st_[0], st_[1], st_[2], st_[3], success_};
    return pack(kReachTag, all);
  }
  void restore_state(const uint8_t* d, uint64_t n) override {
    double all[5];
    unpack(kReachTag, all, d, n, "env.reach");
    std::memcpy(st_, all, sizeof(st_));
    success_ = all[4];
  }

 private:
  double distance() const { return std::hypot(st_[2] - st_[0], st_[3] - st_[1]); }
  void observe(double* obs) const { std::memcpy(obs, st_, sizeof(st_)); }
  uint32_t steps_;
  double step_, radius_;
  double st_[4] = {0, 0, 0, 0};  // x, y, goal_x, goal_y
  double success_ = 0;
};

const hilorl::sdk::Component kComponents[] = {
    sdk::env_component<Pendulum>("env.pendulum",
                                 "Gymnasium Pendulum-v1: swing up and balance a pendulum with bounded torque.",
                                 kPendulumDefaults,
                                 R"json({"max_episode_steps": "the episode's step limit", "g": "gravity, m/s^2"})json"),
    sdk::env_component<Reach>("env.reach", "Move a point in the plane to a goal (dense reward -distance).",
                              kReachDefaults,
                              R"json({"max_episode_steps": "the episode's step limit", "step_size": "the distance one step moves at full action", "goal_radius": "the goal is reached within this distance"})json"),
};

}  // namespace

HLR_SDK_PLUGIN("hilorl-classic", "0.1.0", kComponents)

// Test harness: policy.ddpg and the classic environments from the built plugins through the
// core's host wrapper (tests/common/plugin_component.hpp), and the episode loops of the tests.
#ifndef HILORL_TESTS_DDPG_HARNESS_HPP
#define HILORL_TESTS_DDPG_HARNESS_HPP

#include <cstdint>
#include <string>
#include <vector>

#include "../common/plugin_component.hpp"

namespace harness {

inline const hilorl::ComponentRecord& ddpg() { return hilorl_test::component(HILORL_DDPG_SO, "policy.ddpg"); }

struct Env : hilorl::Environment {
  explicit Env(const std::string& id) : Environment(hilorl_test::component(HILORL_CLASSIC_SO, id), "{}", hilorl::default_host()) {}
};

// policy.ddpg bound to the environment's spaces.
struct Policy : hilorl::Policy {
  Policy(const Env& env, const std::string& cfg, uint64_t seed)
      : hilorl::Policy(ddpg(), cfg, hilorl::default_host(), env.spec().observation, env.spec().action, seed) {}
};

// Train for `steps` env steps, one update per step (SB3's train_freq 1, gradient_steps 1).
inline void train(Env& env, Policy& pol, uint64_t steps, uint64_t seed) {
  std::vector<double> obs(env.obs_dim()), next(env.obs_dim()), act(env.act_dim());
  bool running = false;
  for (uint64_t t = 0; t < steps; ++t) {
    if (!running) {
      env.reset(seed++, obs.data());
      pol.episode_start();
      running = true;
    }
    pol.act(1, obs.data(), true, act.data());
    const hlr_step_result res = env.step(act.data(), next.data());
    pol.observe(obs.data(), act.data(), res.reward, next.data(), res.terminated);
    pol.update(1);
    obs = next;
    running = !(res.terminated || res.truncated);
  }
}

struct Eval {
  double mean_return = 0, success = 0;
};

// Deterministic episodes (explore = 0) from seeds base, base + 1, ...
inline Eval evaluate(Env& env, Policy& pol, int episodes, uint64_t base, uint32_t success_metric = UINT32_MAX) {
  std::vector<double> obs(env.obs_dim()), act(env.act_dim()), metrics(env.spec().metric_count + 1);
  Eval e;
  for (int k = 0; k < episodes; ++k) {
    env.reset(base + k, obs.data());
    double ret = 0;
    hlr_step_result res{};
    do {
      pol.act(1, obs.data(), false, act.data());
      res = env.step(act.data(), obs.data());
      ret += res.reward;
    } while (!res.terminated && !res.truncated);
    e.mean_return += ret / episodes;
    if (success_metric != UINT32_MAX) {
      env.metrics(metrics.data());
      e.success += metrics[success_metric] / episodes;
    }
  }
  return e;
}

}  // namespace harness

#endif

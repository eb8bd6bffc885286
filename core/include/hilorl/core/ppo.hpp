// PPO for planners, once, for any planner: the planner is a differentiable function (logits over
// options from P0) reached through its parameter and gradient buffers; the critic is the core's
// MLP over P0. Clipped objective, clipped value loss, entropy bonus, GAE over volleys, normalised
// advantages, Adam on both.
#pragma once

#include <nlohmann/json.hpp>

#include "hilorl/core/rng.hpp"
#include "hilorl/core/volley.hpp"

namespace hilorl {

// The run config's "ppo" section, typed: made by from() from a resolved run config, whose checks
// have run and whose defaults (run_defaults()) are the only ones.
struct PpoParams {
  double clip, value_clip, gamma, lambda, entropy, value_coef;
  uint32_t epochs, minibatch;
  // "ratio", the ratio's old log-probability: under the update's own noise and the parameters
  // the episodes were collected with ("common_noise"), or as stored at collection ("collected",
  // under other noise, so the ratio is not 1 before any update).
  bool common_noise;
  static PpoParams from(const nlohmann::json& ppo);
};

struct PpoStats {
  double policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_fraction = 0;
  uint32_t samples = 0;
};

PpoStats ppo_update(Hierarchy& h, const std::vector<Episode>& episodes, const PpoParams& p, Rng& rng);

}  // namespace hilorl

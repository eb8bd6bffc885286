// Plain episode rollouts of one environment under a fixed controller (random, zero or a policy
// component), the work behind `hilorl rollout`.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "hilorl/core/components.hpp"

namespace hilorl {

struct RolloutOptions {
  std::string env_id;
  std::string env_config = "{}";
  std::string policy = "random";  // "random", "zero" or a policy component id
  std::string policy_config = "{}";
  uint32_t episodes = 10;
  uint64_t seed = 0;
};

struct RolloutReport {
  uint32_t episodes = 0;
  double mean_return = 0, mean_length = 0;
  std::map<std::string, double> metrics;  // mean over episodes of each metric at episode end
  double steps_per_second = 0;
  uint64_t steps = 0;
  double seconds = 0;
};

RolloutReport rollout(const Registry& registry, const RolloutOptions& options);

}  // namespace hilorl

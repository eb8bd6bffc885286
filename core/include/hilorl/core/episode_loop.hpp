// The one episode loop: whatever acts alone on an environment (an option, a skill in
// pre-training, the flat baseline, a controller in `hilorl rollout`) steps through it here, with
// a step cap, a skill whose done test ends the run, and a per-step callback for learning.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "hilorl/core/components.hpp"

namespace hilorl {

struct StepView {
  const double* obs;   // the observation acted on
  const double* act;
  const double* next;  // the observation after the step
  hlr_step_result result;
  double skill_reward = 0;  // with a skill: its reward and done test after the step
  bool skill_done = false;
};
struct Acting {
  bool explore = false;          // the policy's exploring actions rather than its deterministic ones
  std::optional<uint32_t> skill;  // stop when this skill's done test holds
  uint64_t max_steps = UINT64_MAX;
  std::function<void(const StepView&)> on_step;  // after every step (learning, counting)
};
struct PolicyRun {
  bool done = false;        // the skill's done test held
  bool ended = false;       // the episode ended (terminated or truncated)
  bool terminated = false;  // the episode ended by the MDP, not the step limit
  uint32_t steps = 0;
  double ret = 0;           // the environment's reward summed
};
// What acts: the action for an observation.
using Actor = std::function<void(const double* obs, double* act)>;
// `actor` acts from the environment's current state (observation `obs`, updated in place) until
// the episode ends, `skill`'s done test holds (when given) or max_steps are taken.
PolicyRun run_episode(Environment& env, const Actor& actor, std::vector<double>& obs, const Acting& acting);
// The same with `policy` acting (exploring when acting.explore). The caller starts the policy's
// episode (Policy::episode_start) where it should.
PolicyRun run_policy(Environment& env, Policy& policy, std::vector<double>& obs, const Acting& acting);

// One option acting alone: `policy` acts deterministically as the option of skill `skill` from
// the environment's current state (observation `obs`, updated in place) until the skill's done
// test holds or the episode ends.
PolicyRun run_option(Environment& env, Policy& policy, uint32_t skill, std::vector<double>& obs);

}  // namespace hilorl

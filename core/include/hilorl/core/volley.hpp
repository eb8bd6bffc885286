// Volley rollouts (the paper's Algorithm 1, with Algorithm 2's low-level transitions):
// observation -> P0 -> planner decision delta, taken every `volley` steps -> the chosen option
// acts for the volley -> volley reward r' = the sum of the environment rewards.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <vector>

#include "hilorl/core/hierarchy.hpp"
#include "hilorl/cpp/serial.hpp"

namespace hilorl {

struct Volley {
  std::vector<double> preds;  // P0 at the decision
  std::vector<uint32_t> available;  // the options that could start (the env's initiation sets)
  uint32_t option = 0;
  double logp = 0;            // log pi(option | P0) under the collecting planner
  double value = 0;           // critic value of P0
  double reward = 0;          // r'
  uint32_t steps = 0;
};

struct Episode {
  std::vector<Volley> volleys;
  std::vector<double> final_preds;  // P0 after the last step (for bootstrapping a truncation)
  bool terminated = false;          // the MDP ended (no bootstrap)
  double ret = 0;
  uint32_t length = 0;
  std::vector<double> metrics;
  std::vector<uint32_t> option_steps;  // env steps taken by each option
};

enum class VolleyMode {
  collect,   // sample delta from the training planner; options act deterministically
  joint,     // as collect, and options explore and learn from the surrogate reward
  evaluate,  // delta = argmax of the evaluation planner; options deterministic
};

struct VolleyHooks {
  // Called at every decision with P0, the options that may start (1 / 0 per option) and the
  // planner's choice; may return another option (the automaton replay uses this to take
  // control). Return `choice` to keep it. A returned option that may not start is ignored:
  // `choice` stands.
  std::function<uint32_t(const double* preds, const uint32_t* available, uint32_t choice)> decide;
};

// The volleys of a run, typed: made from a resolved run config by from(), whose checks have run
// and whose defaults (run_defaults()) are the only ones.
struct VolleyParams {
  uint32_t volley;  // "volley": environment steps per decision
  // "volley_ends_at_done", the option's termination condition: the volley also ends when the
  // option's skill reports done (the environment's skill_status), so the planner decides again.
  bool ends_at_done;
  // Joint mode only (the "joint" section):
  double alpha;       // "alpha": the surrogate bonus of Eq. 4
  bool explore;       // "explore": the options explore
  bool skill_reward;  // "option_reward" "skill+env": the option's shaped skill reward is added to R
  static VolleyParams from(const nlohmann::json& run_config);
};

// One episode on worker `w` from `seed`. `noise_seed` seeds the planner's training noise and the
// decision sampling. In joint mode every transition goes to the option that produced it, with
// R = r + alpha * 1[delta' != delta and w' > w] (delta', w' = the planner's choice and the
// critic's value at the next state).
Episode run_volley_episode(Hierarchy& h, Worker& w, uint64_t seed, VolleyMode mode, const VolleyParams& p,
                           const VolleyHooks* hooks = nullptr);

// `count` episodes with seeds derived from `base_seed` + index, on all workers; results in
// episode order and identical for any number of workers (modes collect and evaluate only:
// joint mode learns online and runs on worker 0).
std::vector<Episode> run_volley_episodes(Hierarchy& h, uint64_t base_seed, uint32_t count, VolleyMode mode,
                                         const VolleyParams& p, const VolleyHooks* hooks = nullptr);

// Episodes as bytes, exactly (ranks exchange the episodes each collected).
void write_episodes(sdk::Writer& w, const std::vector<Episode>& episodes);
std::vector<Episode> read_episodes(sdk::Reader& r);

// Softmax in place over n logits; returns log-sum-exp.
double softmax(double* x, uint32_t n);

// Logits of options outside the initiation sets (available[c] == 0) to -inf: the softmax then
// gives them probability 0 and no gradient.
void mask_unavailable(double* logits, const uint32_t* available, uint32_t n);

}  // namespace hilorl

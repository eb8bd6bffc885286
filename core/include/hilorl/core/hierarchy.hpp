// The assembled hierarchy: an environment, the stacked predicate generators (their outputs
// concatenate into P0), the planner over P0, and one option policy per environment skill; plus
// the core's PPO critic (an MLP over P0). Everything is reached through the ABI only.
//
// Rollouts and pre-training runs can run on several workers; each worker owns its own
// environment, generators, planner and option instances (an instance is never called
// concurrently), and replicas are synchronised from worker 0, which holds the learning state.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/core/components.hpp"
#include "hilorl/core/episode_loop.hpp"
#include "hilorl/nn/nn.hpp"

namespace hilorl {

struct Worker {
  std::unique_ptr<Environment> env;
  std::vector<std::unique_ptr<PredicateGenerator>> generators;
  std::unique_ptr<Planner> planner;
  std::vector<std::unique_ptr<Policy>> options;
  // P0 for one observation (the concatenation of every generator's predicates).
  void predicates(const double* obs, double* out);
};

struct PredicateText {
  std::string id, text;
};

// The policy of the option for skill `skill`: the run's `policy`, or the skill's entry in the
// run's `options` ({"id", "config"}, both optional; the config merges over policy.config when the
// id is policy.id's, else replaces it). `skills` are the environment's skill names: an entry
// naming no skill is an error that lists them.
struct OptionPolicy {
  std::string id;
  nlohmann::json config;
};
OptionPolicy option_policy(const nlohmann::json& cfg, const std::vector<std::string>& skills, uint32_t skill);

class Hierarchy {
 public:
  // cfg: the resolved run config (run_config.hpp). `with_planner` = false builds only the
  // environment: the flat baseline needs no predicates, options or planner (nor skills).
  Hierarchy(const Registry& registry, const nlohmann::json& cfg, int workers, bool with_planner = true);

  int workers() const { return static_cast<int>(workers_.size()); }
  Worker& worker(int i) { return *workers_[i]; }
  Worker& master() { return *workers_[0]; }

  uint32_t obs_dim() const { return obs_dim_; }
  uint32_t act_dim() const { return act_dim_; }
  uint32_t predicate_count() const { return n_preds_; }
  uint32_t option_count() const { return static_cast<uint32_t>(option_names_.size()); }
  const std::vector<std::string>& option_names() const { return option_names_; }
  const std::vector<PredicateText>& predicate_texts() const { return pred_text_; }
  const std::vector<std::string>& metric_names() const { return metric_names_; }
  int success_metric() const { return success_metric_; }
  // Index of a metric by name, or -1.
  int metric_index(const std::string& name) const;
  // A formula from explain() with p<i> replaced by readable predicate text.
  std::string readable(const std::string& formula) const;

  // Copy the planner (always) and the option policies (when `options`) from worker 0 to the others.
  void sync_replicas(bool options);

  nn::Mlp<double> critic;      // value of P0
  nn::Adam<double> critic_opt;
  nn::Adam<double> planner_opt;

 private:
  std::unique_ptr<Worker> make_worker(const Registry& registry, const nlohmann::json& cfg, uint64_t seed, bool with_planner);
  std::vector<std::unique_ptr<Worker>> workers_;
  uint32_t obs_dim_ = 0, act_dim_ = 0, n_preds_ = 0;
  std::vector<std::string> option_names_, metric_names_;
  std::vector<PredicateText> pred_text_;
  int success_metric_ = -1;
};

}  // namespace hilorl

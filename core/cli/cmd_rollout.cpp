#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "hilorl/core/rollout.hpp"

namespace hilorl::cli {

nlohmann::json rollout_json(const RolloutReport& r) {
  return {{"episodes", r.episodes},   {"mean_return", r.mean_return},          {"mean_length", r.mean_length},
          {"metrics", r.metrics},     {"steps_per_second", r.steps_per_second}, {"steps", r.steps},
          {"seconds", r.seconds}};
}

void print_rollout(const RolloutOptions& o, const RolloutReport& r, bool json) {
  if (json) {
    std::printf("%s\n", rollout_json(r).dump(2).c_str());
    return;
  }
  std::printf("%s, policy %s, %u episodes, seed %llu\n", o.env_id.c_str(), o.policy.c_str(), r.episodes,
              static_cast<unsigned long long>(o.seed));
  std::printf("  mean return %.4f   mean length %.2f   %.0f steps/s\n", r.mean_return, r.mean_length,
              r.steps_per_second);
  for (const auto& [k, v] : r.metrics) std::printf("  %-16s %.4f\n", k.c_str(), v);
}

void add_rollout(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("rollout", "Run episodes of an environment under a fixed controller");
  auto o = std::make_shared<RolloutOptions>();
  auto json = std::make_shared<bool>(false);
  auto env_cfg = std::make_shared<std::string>();
  auto pol_cfg = std::make_shared<std::string>();
  cmd->add_option("--env", o->env_id, "Environment component id (see `hilorl plugins`)")->required();
  cmd->add_option("--env-config", *env_cfg, "Environment config: a JSON object or a JSON file");
  cmd->add_option("--policy", o->policy, "random, zero, or a policy component id (untrained, deterministic)")
      ->capture_default_str();
  cmd->add_option("--policy-config", *pol_cfg, "Policy config: a JSON object or a JSON file");
  cmd->add_option("--episodes", o->episodes, "Number of episodes")->capture_default_str()->check(at_least(1));
  cmd->add_option("--seed", o->seed, "Seed")->capture_default_str()->check(at_least(0));
  cmd->add_flag("--json", *json, "Print JSON: episodes, mean_return, mean_length, metrics, steps_per_second");
  cmd->callback([&ctx, o, json, env_cfg, pol_cfg] {
    if (!env_cfg->empty()) o->env_config = json_arg(*env_cfg, "--env-config");
    if (!pol_cfg->empty()) o->policy_config = json_arg(*pol_cfg, "--policy-config");
    print_rollout(*o, rollout(ctx.registry(), *o), *json);
  });
}

}  // namespace hilorl::cli

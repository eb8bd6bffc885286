#include <cstdio>

#include "cli.hpp"
#include "hilorl/core/rollout.hpp"

namespace hilorl::cli {

void print_rollout(const RolloutOptions& o, const RolloutReport& r, bool json);

void add_run(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("run", "The main job on embedded defaults");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->callback([&ctx, json] {
    RolloutOptions o;
    o.env_id = "env.waypoints";
    o.episodes = 20;
    print_rollout(o, rollout(ctx.registry(), o), *json);
  });
}

}  // namespace hilorl::cli

#include <cstdio>

#include "cli.hpp"
#include "hilorl/core/describe.hpp"

namespace hilorl::cli {

void add_describe(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("describe",
                                 "Everything about one component, from the component itself: kind, plugin file and versions, "
                                 "config keys with defaults, types and meanings; an environment's observation and action (index, name, "
                                 "bounds, meaning), metrics, skills, capabilities and default predicates; with --env, a predicate "
                                 "generator's predicates over that environment's observation");
  auto id = std::make_shared<std::string>();
  auto o = std::make_shared<DescribeOptions>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("ID", *id, "Component id (see `hilorl plugins`)")->required();
  cmd->add_option("--config", o->config,
                  "The component's config: a JSON object or file (default: its defaults); for a predicate generator "
                  "bound with --env, env-default = the environment's default predicates");
  cmd->add_option("--env", o->env, "For a predicate generator: bind it to this environment's observation");
  cmd->add_option("--env-config", o->env_config, "The --env environment's config: a JSON object or file");
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->callback([&ctx, id, o, json] {
    DescribeOptions opts = *o;
    if (!opts.config.empty() && opts.config != "env-default") opts.config = json_arg(opts.config, "--config");
    if (!opts.env_config.empty()) opts.env_config = json_arg(opts.env_config, "--env-config");
    const nlohmann::json d = describe_component(ctx.registry(), *id, opts);
    std::printf("%s", *json ? (d.dump(2) + "\n").c_str() : describe_text(d).c_str());
  });
}

}  // namespace hilorl::cli

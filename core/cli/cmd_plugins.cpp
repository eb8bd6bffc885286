#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli.hpp"

namespace hilorl::cli {

void add_plugins(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("plugins", "List every loaded component: kind, id, plugin file and versions");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "Print JSON, with each component's config keys and defaults");
  cmd->callback([&ctx, json] {
    Registry& reg = ctx.registry();
    nlohmann::json out = nlohmann::json::array();
    for (const auto& c : reg.components()) {
      out.push_back(component_listing(c.library->entry(), *c.component, c.library->path()));
      // Every config key with its default (`hilorl describe ID` adds types and an env's spaces).
      out.back()["config"] = nlohmann::json::parse(c.component->default_config_json ? c.component->default_config_json : "{}");
    }
    if (*json) {
      std::printf("%s\n", out.dump(2).c_str());
      return;
    }
    if (out.empty()) std::printf("no plugins loaded (search path: HILORL_PLUGIN_PATH, then the default folder)\n");
    for (const auto& c : out)
      std::printf("%-11s %-26s %s %s (ABI %s)  %s\n", c["kind"].get<std::string>().c_str(),
                  c["id"].get<std::string>().c_str(), c["plugin"].get<std::string>().c_str(),
                  c["plugin_version"].get<std::string>().c_str(), c["abi_version"].get<std::string>().c_str(),
                  c["file"].get<std::string>().c_str());
  });
}

}  // namespace hilorl::cli

#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "hilorl/core/error.hpp"
#include "hilorl/core/plugin_calls.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/cpp/error.hpp"

namespace hilorl::cli {

Registry& Context::registry() {
  if (!registry_) {
    static const std::pair<const char*, uint32_t> levels[] = {
        {"debug", HLR_LOG_DEBUG}, {"info", HLR_LOG_INFO}, {"warning", HLR_LOG_WARN}, {"error", HLR_LOG_ERROR}};
    for (auto [name, level] : levels)
      if (log_level == name) set_log_level(level);
    set_output_checks(!no_output_checks);
    start_call_watchdog(call_timeout);
    registry_ = std::make_unique<Registry>();
    for (const auto& p : plugin_paths) registry_->load_path(p);
    if (!no_search_path) registry_->load_search_path();
  }
  return *registry_;
}

CLI::Validator at_least(long long least) {
  const std::string want = "must be a whole number >= " + std::to_string(least);
  return CLI::Validator(
      [least, want](std::string& s) -> std::string {
        size_t used = 0;
        long long v = 0;
        try {
          v = std::stoll(s, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != s.size() || v < least) return want + ", got '" + s + "'";
        return {};
      },
      ">=" + std::to_string(least));
}

std::string json_arg(const std::string& value, const std::string& what) {
  std::string text = value;
  std::string where = what;
  size_t first = value.find_first_not_of(" \t\n");
  if (first == std::string::npos || value[first] != '{') {
    std::ifstream f(value);
    if (!f) throw Error(what + ": '" + sdk::excerpt(value, 120) + "' is neither a JSON object nor a readable file");
    text = read_config_file(value);
    where = what + " " + value;
  }
  // Checked here as the components will read it: the text goes on as a C string.
  if (!parse_config(text, where).is_object()) throw Error(where + ": expected a JSON object");
  return text;
}

}  // namespace hilorl::cli

int main(int argc, char** argv) {
  using namespace hilorl::cli;
  hilorl::install_fatal_signal_report();
  CLI::App app{"hilorl: hierarchical logical reinforcement learning (a logic planner over predicates\n"
               "choosing among learned option policies), with automaton synthesis."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("hilorl ") + HILORL_VERSION);
  Context ctx;
  app.add_option("--plugin", ctx.plugin_paths, "Load a plugin file or every .so in a folder (repeatable)");
  app.add_flag("--no-search-path", ctx.no_search_path,
               "Do not load plugins from HILORL_PLUGIN_PATH and the default plugin folder");
  app.add_option("--log-level", ctx.log_level, "debug, info, warning or error")
      ->check(CLI::IsMember({"debug", "info", "warning", "error"}));
  app.add_option("--call-timeout", ctx.call_timeout,
                 "Stop with a report naming the component and call when one plugin call runs longer than this many "
                 "seconds (0: no limit)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e9));
  app.add_flag("--no-output-checks", ctx.no_output_checks,
               "Do not check what plugins return (finite, in-bounds observations and rewards, predicates in [0, 1], "
               "finite actions and logits); for benchmarks");
  add_plugins(app, ctx);
  add_describe(app, ctx);
  add_new_plugin(app, ctx);
  add_rollout(app, ctx);
  add_train(app, ctx);
  add_automaton(app, ctx);
  add_report(app, ctx);
  add_run(app, ctx);
  add_sweep(app, ctx);
  add_chain(app, ctx);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hilorl: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

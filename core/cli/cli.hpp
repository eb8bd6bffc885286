// The hilorl command line: one file per subcommand, each adding itself to the app.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hilorl/core/registry.hpp"
#include "hilorl/core/automaton.hpp"
#include "hilorl/core/trainer.hpp"

namespace hilorl::cli {

// Options shared by every subcommand and the registry they load lazily.
struct Context {
  std::vector<std::string> plugin_paths;  // --plugin, in addition to the search path
  bool no_search_path = false;
  std::string log_level = "warning";
  double call_timeout = 600;  // seconds one plugin call may run (0: no limit)
  bool no_output_checks = false;
  // Applies the options above, then loads the plugins (once).
  Registry& registry();

 private:
  std::unique_ptr<Registry> registry_;
};

// A whole-number option that must be at least `least`: "--episodes: must be a whole number >= 1, got 0".
CLI::Validator at_least(long long least);

// A JSON object given inline or as a file name. `what` names the option in errors.
std::string json_arg(const std::string& value, const std::string& what);

// The options every training command shares.
struct TrainSetup {
  explicit TrainSetup(CLI::App* cmd);
  // `from_run` non-empty: that run's config.json is the base instead of the defaults and preset.
  TrainOptions options(const std::string& from_run = "") const;
  std::string config_file, env, out;
  std::vector<std::string> sets;
  uint64_t seed = 0;
  uint32_t workers = 1;
  CLI::Option *seed_opt = nullptr, *workers_opt = nullptr;  // given or not (no value stands for "unset")
  bool resume = false;
};
// Run the stages with progress on stderr; Ctrl-C stops cleanly (exit 130) keeping the checkpoint.
EvalReport run_training(Context& ctx, TrainOptions o);
// Run `work` with Ctrl-C stopping its training cleanly (exit 130, the checkpoints kept).
void interruptible(const std::function<void()>& work);
void print_eval(const EvalReport& r, const std::string& title);

void print_replay(const ReplayResult& r);
void print_automaton(const AutomatonSummary& a);
void add_automaton(CLI::App& app, Context& ctx);

void add_report(CLI::App& app, Context& ctx);

void add_plugins(CLI::App& app, Context& ctx);
void add_describe(CLI::App& app, Context& ctx);
void add_new_plugin(CLI::App& app, Context& ctx);
void add_train(CLI::App& app, Context& ctx);
void add_rollout(CLI::App& app, Context& ctx);
void add_run(CLI::App& app, Context& ctx);
void add_sweep(CLI::App& app, Context& ctx);
void add_chain(CLI::App& app, Context& ctx);

}  // namespace hilorl::cli

#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "hilorl/core/cluster.hpp"
#include "hilorl/core/error.hpp"
#ifdef HILORL_WITH_MPI
#include "hilorl/core/mpi_cluster.hpp"
#endif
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

namespace {

// An error ends this process; under mpirun, with more than one rank, it ends the whole job and
// says which rank failed.
int fail(const char* what) {
  const hilorl::Cluster& c = hilorl::cluster();
  if (c.size() == 1) {
    std::fprintf(stderr, "hilorl: error: %s\n", what);
    return 1;
  }
  std::fprintf(stderr, "hilorl: error on %s: %s\n", hilorl::rank_name(c).c_str(), what);
#ifdef HILORL_WITH_MPI
  hilorl::mpi::abort(1);
#endif
  return 1;
}

#ifndef HILORL_WITH_MPI
// Started by mpirun or srun as one of several ranks: a build without MPI would run the same
// command N times over, each process alone.
const char* several_ranks() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"})
    if (const char* n = std::getenv(v); n && std::atoi(n) > 1) return v;
  return nullptr;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  using namespace hilorl::cli;
  hilorl::install_fatal_signal_report();
#ifdef HILORL_WITH_MPI
  hilorl::mpi::start(&argc, &argv);
#else
  if (const char* v = several_ranks()) {
    std::fprintf(stderr,
                 "hilorl: error: started as one of %s ranks (%s), but this hilorl was built without MPI: install OpenMPI "
                 "(libopenmpi-dev) and build again, or run it without mpirun / srun\n",
                 std::getenv(v), v);
    return 1;
  }
#endif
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
  // Under mpirun with several ranks: train and pretrain share one run's work, sweep hands out
  // its runs; every other command is one process's work.
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    const std::string name = sub->get_name();
    if (name == "train" || name == "pretrain" || name == "sweep") continue;
    sub->preparse_callback([name](size_t) {
      const hilorl::Cluster& c = hilorl::cluster();
      if (c.size() > 1)
        throw hilorl::Error("hilorl " + name + " runs in one process, not under mpirun with " + std::to_string(c.size()) +
                            " ranks (mpirun runs train, pretrain and sweep)");
    });
  }
  int code = 0;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Every rank parses the same command line: rank 0 says what is wrong (or prints the help).
    code = hilorl::cluster().rank() == 0 ? app.exit(e) : e.get_exit_code();
  } catch (const std::exception& e) {
    return fail(e.what());
  }
#ifdef HILORL_WITH_MPI
  hilorl::mpi::finish();
#endif
  return code;
}

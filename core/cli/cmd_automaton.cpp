// automaton: synthesise, minimise, export and replay the automaton of a trained run.
#include <cstdio>

#include "cli.hpp"

namespace hilorl::cli {

void print_automaton(const AutomatonSummary& a) {
  std::printf("automaton: %u states (unminimised %u) from %u traces, %u accepted; replay: agreement %.3f, success %.3f\n",
              a.states, a.unminimised_states, a.traces, a.successes, a.agreement, a.replay_success);
  for (const auto& f : a.files) std::printf("  %s\n", f.c_str());
}

void add_automaton(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("automaton", "Synthesise the automaton of a trained run (Algorithm 3), minimise it "
                                              "(Hopcroft), export JSON / DOT / SVG and replay it as a controller");
  auto run_dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto traces = std::make_shared<uint32_t>(0);
  auto replay_eps = std::make_shared<uint32_t>(0);
  cmd->add_option("--run", *run_dir, "Run directory")->required();
  cmd->add_option("--traces", *traces, "Traces to record (default: the run config's automaton.traces)");
  cmd->add_option("--replay", *replay_eps, "Episodes of automaton replay (default: automaton.replay_episodes)");
  cmd->add_option("--out", *out, "Output folder (default RUN/automaton)");
  cmd->callback([&ctx, run_dir, out, traces, replay_eps] {
    auto t = Trainer::open_run(ctx.registry(), *run_dir, 1);
    const auto& ac = t->config()["automaton"];
    uint32_t n = *traces ? *traces : ac["traces"].get<uint32_t>();
    uint32_t m = *replay_eps ? *replay_eps : ac["replay_episodes"].get<uint32_t>();
    print_automaton(synthesise_and_write(t->hierarchy(), t->config(), n, m, out->empty() ? *run_dir + "/automaton" : *out));
  });
}

}  // namespace hilorl::cli

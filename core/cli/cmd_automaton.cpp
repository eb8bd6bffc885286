// automaton: synthesise, minimise, export and replay the automaton of a trained run.
#include <cstdio>

#include "cli.hpp"
#include "hilorl/core/automaton.hpp"
#include "hilorl/core/rng.hpp"

namespace hilorl::cli {

AutomatonSummary synthesise_run(Trainer& t, uint32_t traces, uint32_t replay_episodes, const std::string& out_dir) {
  Hierarchy& h = t.hierarchy();
  const auto& cfg = t.config();
  const uint32_t volley = cfg["volley"];
  const uint64_t seed = cfg["seed"];
  SynthesisResult s = synthesise(h, traces, volley, Rng::derive(seed, 5000));
  ReplayResult r = replay(h, s, replay_episodes, volley, Rng::derive(seed, 6000));
  AutomatonSummary sum;
  sum.files = write_automaton_files(h, s, &r, out_dir);
  sum.states = static_cast<uint32_t>(s.minimised.states.size());
  sum.unminimised_states = static_cast<uint32_t>(s.unminimised.states.size());
  sum.traces = s.traces;
  sum.successes = s.successes;
  sum.agreement = r.agreement;
  sum.replay_success = r.success;
  return sum;
}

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
    print_automaton(synthesise_run(*t, n, m, out->empty() ? *run_dir + "/automaton" : *out));
  });
}

}  // namespace hilorl::cli

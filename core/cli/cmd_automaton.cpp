// automaton: synthesise, minimise, export and replay the automaton of a trained run.
#include <cstdio>

#include "cli.hpp"

namespace hilorl::cli {

void print_replay(const ReplayResult& r) {
  std::printf("replay on %u held-out episodes: agreement %.4f (%llu of %llu decisions as the planner, %llu undecided)\n",
              r.episodes, r.agreement, static_cast<unsigned long long>(r.agreed), static_cast<unsigned long long>(r.decisions),
              static_cast<unsigned long long>(r.undecided));
  std::printf("  %-16s %-28s %s\n", "", "automaton [95 % CI]", "planner [95 % CI]");
  const auto row = [](const std::string& name, const MetricStat& a, const MetricStat& p) {
    const bool inside = p.contains(a.mean);
    std::printf("  %-16s %.4f [%.4f, %.4f]   %.4f [%.4f, %.4f]%s\n", name.c_str(), a.mean, a.low, a.high, p.mean, p.low,
                p.high, inside ? "" : "  (outside the planner's interval)");
  };
  row("return", r.controller.ret, r.planner.ret);
  row("length", r.controller.length, r.planner.length);
  for (const auto& [k, v] : r.controller.metrics) row(k, v, r.planner.metrics.at(k));
}

void print_automaton(const AutomatonSummary& a) {
  std::printf("automaton: %u state%s (unminimised %u) from %u traces, %u accepted; %u decision rule%s\n", a.states,
              a.states == 1 ? "" : "s", a.unminimised_states, a.traces, a.successes, a.rules, a.rules == 1 ? "" : "s");
  print_replay(a.replay);
  for (const auto& f : a.files) std::printf("  %s\n", f.c_str());
}

void add_automaton(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("automaton", "Synthesise the automaton of a trained run (Algorithm 3), minimise it "
                                              "(Hopcroft), give each state a decision list, export JSON / DOT / SVG and replay it as the "
                                              "controller on held-out episodes against the planner");
  auto run_dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto traces = std::make_shared<uint32_t>(0);
  auto replay_eps = std::make_shared<uint32_t>(0);
  cmd->add_option("--run", *run_dir, "Run directory")->required();
  cmd->add_option("--traces", *traces, "Traces to record (default: the run config's automaton.traces)")->check(at_least(1));
  cmd->add_option("--replay", *replay_eps,
                  "Held-out episodes of automaton replay against the planner (default: automaton.replay_episodes)")
      ->check(at_least(1));
  auto max_rules = std::make_shared<uint32_t>(0), max_literals = std::make_shared<uint32_t>(0);
  cmd->add_option("--max-rules", *max_rules, "Rules per state's decision list before its default (default: automaton.max_rules)")
      ->check(at_least(1));
  cmd->add_option("--max-literals", *max_literals, "Literals per rule's guard (default: automaton.max_literals)")->check(at_least(1));
  cmd->add_option("--out", *out, "Output folder (default RUN/automaton)");
  cmd->callback([&ctx, run_dir, out, traces, replay_eps, max_rules, max_literals] {
    auto t = Trainer::open_run(ctx.registry(), *run_dir, 1);
    // The caps only shape the explanation, so a finished run may be explained under others.
    nlohmann::json cfg = t->config();
    if (*max_rules) cfg["automaton"]["max_rules"] = *max_rules;
    if (*max_literals) cfg["automaton"]["max_literals"] = *max_literals;
    const auto& ac = cfg["automaton"];
    uint32_t n = *traces ? *traces : ac["traces"].get<uint32_t>();
    uint32_t m = *replay_eps ? *replay_eps : ac["replay_episodes"].get<uint32_t>();
    print_automaton(synthesise_and_write(t->hierarchy(), cfg, n, m, out->empty() ? *run_dir + "/automaton" : *out));
  });
}

}  // namespace hilorl::cli

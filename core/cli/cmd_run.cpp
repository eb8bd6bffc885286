// run: the main job on embedded defaults: highway, every stage, evaluation, the automaton.
#include <cstdio>
#include <thread>

#include "cli.hpp"
#include "hilorl/core/report.hpp"

namespace hilorl::cli {

void add_run(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("run", "The main job on embedded defaults: train on highway (pre-train the options, "
                                        "the planner, jointly), evaluate, synthesise the automaton");
  auto setup = std::make_shared<TrainSetup>(cmd);
  setup->env = "env.highway";
  setup->workers_opt->description("Worker threads (default: one per core; results do not depend on it)");
  cmd->callback([&ctx, setup] {
    TrainOptions o = setup->options();
    if (!setup->workers_opt->count()) o.config["workers"] = std::max(1u, std::thread::hardware_concurrency());
    EvalReport r = run_training(ctx, o);
    Trainer t(ctx.registry(), [&] {
      TrainOptions again = o;
      again.resume = true;  // the finished run: nothing left to train
      return again;
    }());
    AutomatonSummary a = synthesise_and_write(t.hierarchy(), o.config, o.config["automaton"]["traces"],
                                              o.config["automaton"]["replay_episodes"], o.out_dir + "/automaton");
    std::printf("\n== hilorl run: %s ==\n", o.config["env"]["id"].get<std::string>().c_str());
    print_eval(r, "evaluation");
    print_automaton(a);
    std::printf("report: %s\n", write_run_report(&t, o.out_dir, 6).c_str());
    std::printf("run directory: %s\n", o.out_dir.c_str());
  });
}

}  // namespace hilorl::cli

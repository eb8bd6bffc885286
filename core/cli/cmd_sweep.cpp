// sweep: one configuration over several seeds, and its metrics across them.
#include <cstdio>

#include "cli.hpp"
#include "hilorl/core/sweep.hpp"

namespace hilorl::cli {

void add_sweep(CLI::App& app, Context& ctx) {
  auto* cmd = app.add_subcommand("sweep", "Train and evaluate one configuration for each of several seeds (run S in "
                                          "OUT/sS, continued if it has a checkpoint) and report the metrics across seeds");
  auto setup = std::make_shared<TrainSetup>(cmd);
  // The seeds are --seeds; a run with a checkpoint always continues.
  cmd->remove_option(setup->seed_opt);
  setup->seed_opt = nullptr;
  cmd->remove_option(cmd->get_option("--resume"));
  cmd->get_option("--out")->description("The sweep's folder (default runs/<env>-sweep)");
  auto seeds = std::make_shared<std::string>("0-4");
  auto jobs = std::make_shared<int>(1);
  auto no_joint = std::make_shared<bool>(false), flat = std::make_shared<bool>(false), json = std::make_shared<bool>(false);
  auto pool = std::make_shared<std::string>(), shard = std::make_shared<std::string>(),
       summarise = std::make_shared<std::string>();
  cmd->add_option("--seeds", *seeds, "Seeds: a range and / or a list, e.g. 0-9 or 0,3,7")->capture_default_str();
  cmd->add_option("--jobs", *jobs, "Runs at once, one thread each (results do not depend on it)")
      ->capture_default_str()
      ->check(at_least(1));
  cmd->add_flag("--no-joint", *no_joint, "Stop each run after planner training (HiLoRL*)");
  cmd->add_flag("--flat", *flat, "The flat baseline instead of the hierarchy");
  cmd->add_option("--pool", *pool, "Pre-trained options per run: DIR/pretrained, {seed} in DIR replaced by the run's seed");
  cmd->add_option("--shard", *shard,
                  "Run only the K-th of N slices of the sweep (K/N, 1 <= K <= N: the seeds at positions K, K + N, ...), "
                  "e.g. one task of a Slurm job array: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT with "
                  "--array=1-N; writes OUT/shard-K-of-N.json, not sweep.json");
  cmd->add_option("--summarise", *summarise,
                  "Train nothing: merge the slices (--shard) of the sweep in this folder into its sweep.json, as one "
                  "sweep over all seeds writes it")
      ->excludes("--shard");
  cmd->add_flag("--json", *json, "Print sweep.json");
  cmd->footer("Under mpirun (mpirun -np N hilorl sweep ...), rank 0 hands the runs out to the ranks as a work queue "
              "and writes sweep.json, the same as --jobs gives; each rank trains one run at a time.");
  cmd->callback([&ctx, setup, seeds, jobs, no_joint, flat, pool, json, shard, summarise] {
    SweepReport r;
    SweepOptions s;
    if (!summarise->empty()) {
      if (cluster().size() > 1) throw Error("--summarise reads files and trains nothing: run it without mpirun");
      r = summarise_sweep(*summarise);
      s.base.out_dir = *summarise;
    } else {
      s.base = setup->options();
      s.base.cluster = nullptr;  // each run is one rank's
      if (cluster().size() > 1) s.cluster = &cluster();
      if (!shard->empty()) s.shard = parse_shard(*shard);
      if (setup->out.empty()) s.base.out_dir = "runs/" + s.base.config["env"]["id"].get<std::string>() + "-sweep";
      s.base.no_joint = *no_joint;
      s.base.flat = *flat;
      if (!pool->empty()) s.base.pool_dir = *pool + "/pretrained";
      s.seeds = parse_seeds(*seeds);
      s.jobs = *jobs;
      s.finished = [](uint64_t seed, const EvalReport& e) {
        std::fprintf(stderr, "seed %llu done: mean return %.4f", static_cast<unsigned long long>(seed), e.ret.mean);
        for (const auto& [k, v] : e.metrics) std::fprintf(stderr, ", %s %.4f", k.c_str(), v.mean);
        std::fprintf(stderr, "\n");
      };
      interruptible([&] { r = run_sweep(ctx.registry(), s); });
    }
    if (cluster().rank() != 0) return;
    if (*json) {
      std::printf("%s\n", r.to_json().dump(2).c_str());
      return;
    }
    std::printf("%-8s %12s %12s", "seed", "mean_return", "mean_length");
    for (const auto& [k, v] : r.metrics) std::printf(" %12s", k.c_str());
    std::printf("\n");
    for (size_t i = 0; i < r.runs.size(); ++i) {
      std::printf("%-8llu %12.4f %12.4f", static_cast<unsigned long long>(r.seeds[i]), r.runs[i].ret.mean, r.runs[i].length.mean);
      for (const auto& [k, v] : r.runs[i].metrics) std::printf(" %12.4f", v.mean);
      std::printf("\n");
    }
    std::printf("%-8s %12.4f %12.4f", "mean", r.ret.mean, r.length.mean);
    for (const auto& [k, v] : r.metrics) std::printf(" %12.4f", v.mean);
    std::printf("\n%-8s %12s %12s", "95% CI", "", "");
    for (const auto& [k, v] : r.metrics) std::printf(" %5.3f-%-6.3f", v.low, v.high);
    if (s.shard.count > 1)
      std::printf("\n(over the %zu seeds of shard %u of %u, Student t)\nshard: %s/shard-%u-of-%u.json; merge the shards "
                  "with hilorl sweep --summarise %s\n",
                  r.runs.size(), s.shard.index, s.shard.count, s.base.out_dir.c_str(), s.shard.index, s.shard.count,
                  s.base.out_dir.c_str());
    else
      std::printf("\n(over %zu seeds, Student t)\nsweep: %s/sweep.json\n", r.runs.size(), s.base.out_dir.c_str());
  });
}

}  // namespace hilorl::cli

// A configuration over several seeds: one run per seed (each a run directory of its own), then
// the evaluation's metrics across the seeds. Single seeds of a hierarchy are noisy; a sweep is
// how configurations are compared.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hilorl/core/trainer.hpp"

namespace hilorl {

// The K-th of N slices of a sweep (1 <= K <= N): the runs i with i % N == K - 1.
struct Shard {
  uint32_t index = 1, count = 1;
};
// "K/N"; errors name the bad part (e.g. "3/2": K outside 1 to 2).
Shard parse_shard(const std::string& spec);

struct SweepOptions {
  // The runs' options: the config's seed is replaced per run, out_dir is the sweep's folder
  // (run S goes to out_dir/sS), and a pool_dir containing "{seed}" has it replaced. A run whose
  // folder holds a checkpoint continues from it (a finished one is only evaluated again).
  TrainOptions base;
  std::vector<uint64_t> seeds;
  int jobs = 1;  // runs at once, each on one thread (progress is shown only with 1)
  // The ranks that share the sweep (null or one rank: this process): rank 0 hands the runs out
  // as a work queue and writes sweep.json; each run is one rank's.
  Cluster* cluster = nullptr;
  // Only this slice (--shard K/N, without MPI): its runs and out_dir/shard-K-of-N.json, no
  // sweep.json (summarise_sweep merges the slices).
  Shard shard;
  std::function<void(uint64_t seed, const EvalReport&)> finished;  // after each run, one at a time
};

struct SweepReport {
  std::vector<uint64_t> seeds;
  std::vector<EvalReport> runs;  // in the order of `seeds`
  // Across the runs: the mean of the runs' means, with a 95 % Student-t interval over seeds.
  MetricStat ret, length;
  std::map<std::string, MetricStat> metrics;
  nlohmann::json to_json() const;
};

// "0-4", "0,3,7" or a mix ("0-2,9"): the seeds in the given order. Errors name the bad part.
std::vector<uint64_t> parse_seeds(const std::string& spec);

// Runs every seed (writing out_dir/sweep.json at the end) and returns the report; a slice
// (options.shard) returns the report of its runs only; under MPI, ranks other than 0 return an
// empty report.
SweepReport run_sweep(const Registry& registry, const SweepOptions& options);

// The report of a sweep run in slices (--shard): every slice's shard file and run folders in
// out_dir, merged into out_dir/sweep.json — the file the whole sweep in one go writes.
SweepReport summarise_sweep(const std::string& out_dir);

}  // namespace hilorl

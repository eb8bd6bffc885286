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

struct SweepOptions {
  // The runs' options: the config's seed is replaced per run, out_dir is the sweep's folder
  // (run S goes to out_dir/sS), and a pool_dir containing "{seed}" has it replaced. A run whose
  // folder holds a checkpoint continues from it (a finished one is only evaluated again).
  TrainOptions base;
  std::vector<uint64_t> seeds;
  int jobs = 1;  // runs at once, each on one thread (progress is shown only with 1)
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

// Runs every seed (writing out_dir/sweep.json at the end) and returns the report.
SweepReport run_sweep(const Registry& registry, const SweepOptions& options);

}  // namespace hilorl

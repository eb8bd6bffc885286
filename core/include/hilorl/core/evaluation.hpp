// Evaluation statistics, in one place: the mean and 95 % interval of every quantity, and the
// report of a set of evaluation episodes (the hierarchy's, or one policy's acting alone).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hilorl {

class Hierarchy;
struct Episode;

struct MetricStat {
  double mean = 0, low = 0, high = 0;  // 95 % confidence interval
  // Within the interval, up to rounding (Wilson's bound for an all-zero rate is 0 only nearly).
  bool contains(double v) const { return v >= low - 1e-12 && v <= high + 1e-12; }
  nlohmann::json to_json() const { return {{"mean", mean}, {"ci95", {low, high}}}; }
};

// The mean of xs and mean +- quantile x its standard error (sample variance; no interval for
// fewer than 2 values): quantile 1.96 for a normal 95 % interval, Student's t for few samples.
MetricStat mean_interval(const std::vector<double>& xs, double quantile);
// Mean and a 95 % interval: Wilson's for rates (values all 0 or 1), mean_interval's otherwise.
MetricStat summarise(const std::vector<double>& xs);

struct EvalReport {
  uint32_t episodes = 0;
  MetricStat ret, length;
  std::map<std::string, MetricStat> metrics;
  std::map<std::string, double> option_share;  // fraction of steps each option acted
  // Fraction of the episodes that terminated (an MDP end, not the step limit) while each option
  // acted: on highway, where the crashes happen; on Fetch-like tasks, which option finishes.
  std::map<std::string, double> terminated_in;
  double seconds = 0, steps_per_second = 0;
  uint64_t steps = 0;
  nlohmann::json to_json() const;
};

// An evaluation's episodes, added one at a time, summarised by report().
class EvalTally {
 public:
  explicit EvalTally(std::vector<std::string> metric_names);
  void add(double ret, uint32_t length, const std::vector<double>& metrics);
  // Episodes, steps, and the return, length and every metric with its interval; the option
  // shares, where the episodes terminated and the timing are the caller's.
  EvalReport report() const;

 private:
  std::vector<std::string> names_;
  std::vector<double> rets_, lengths_;
  std::vector<std::vector<double>> metrics_;
  uint64_t steps_ = 0;
};

// The evaluation of these episodes (every metric with its interval, the option shares, where
// they terminated); seconds and steps per second are the caller's to fill.
EvalReport episodes_report(const Hierarchy& h, const std::vector<Episode>& episodes);

// Fills in the timing of an evaluation that began at `started` (seconds, any fixed origin).
void set_timing(EvalReport& report, double started);
double now_seconds();

}  // namespace hilorl

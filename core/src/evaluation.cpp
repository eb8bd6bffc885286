#include "hilorl/core/evaluation.hpp"

#include <chrono>
#include <cmath>

#include "hilorl/core/seed_streams.hpp"
#include "hilorl/core/trainer.hpp"
#include "hilorl/core/volley.hpp"

namespace hilorl {

MetricStat mean_interval(const std::vector<double>& xs, double quantile) {
  MetricStat s;
  if (xs.empty()) return s;
  const double n = static_cast<double>(xs.size());
  double sum = 0, var = 0;
  for (double x : xs) sum += x;
  s.mean = sum / n;
  for (double x : xs) var += (x - s.mean) * (x - s.mean);
  const double half = n > 1 ? quantile * std::sqrt(var / (n - 1) / n) : 0.0;
  s.low = s.mean - half;
  s.high = s.mean + half;
  return s;
}

MetricStat summarise(const std::vector<double>& xs) {
  const double z = 1.959963984540054, n = static_cast<double>(xs.size());
  bool binary = !xs.empty();
  for (double x : xs) binary = binary && (x == 0.0 || x == 1.0);
  if (!binary) return mean_interval(xs, z);
  MetricStat s;
  double sum = 0;
  for (double x : xs) sum += x;
  s.mean = sum / n;
  const double centre = (s.mean + z * z / (2 * n)) / (1 + z * z / n);
  const double half = z * std::sqrt(s.mean * (1 - s.mean) / n + z * z / (4 * n * n)) / (1 + z * z / n);
  s.low = centre - half;
  s.high = centre + half;
  return s;
}

nlohmann::json EvalReport::to_json() const {
  nlohmann::json m = nlohmann::json::object();
  for (const auto& [k, v] : metrics) m[k] = v.to_json();
  return {{"episodes", episodes},        {"mean_return", ret.to_json()}, {"mean_length", length.to_json()},
          {"metrics", m},                {"option_share", option_share},   {"terminated_in", terminated_in},
          {"seconds", seconds},          {"steps_per_second", steps_per_second}};
}

EvalTally::EvalTally(std::vector<std::string> metric_names) : names_(std::move(metric_names)), metrics_(names_.size()) {}

void EvalTally::add(double ret, uint32_t length, const std::vector<double>& metrics) {
  rets_.push_back(ret);
  lengths_.push_back(length);
  for (size_t i = 0; i < metrics_.size(); ++i) metrics_[i].push_back(metrics[i]);
  steps_ += length;
}

EvalReport EvalTally::report() const {
  EvalReport rep;
  rep.episodes = static_cast<uint32_t>(rets_.size());
  rep.steps = steps_;
  rep.ret = summarise(rets_);
  rep.length = summarise(lengths_);
  for (size_t i = 0; i < metrics_.size(); ++i) rep.metrics[names_[i]] = summarise(metrics_[i]);
  return rep;
}

EvalReport episodes_report(const Hierarchy& h, const std::vector<Episode>& eps) {
  EvalTally tally(h.metric_names());
  std::vector<double> share(h.option_count(), 0.0), ended(h.option_count(), 0.0);
  for (const auto& e : eps) {
    tally.add(e.ret, e.length, e.metrics);
    for (size_t k = 0; k < share.size(); ++k) share[k] += e.option_steps[k];
    if (e.terminated && !e.volleys.empty()) ended[e.volleys.back().option] += 1;
  }
  EvalReport rep = tally.report();
  for (size_t k = 0; k < share.size(); ++k) {
    rep.option_share[h.option_names()[k]] = rep.steps ? share[k] / rep.steps : 0.0;
    rep.terminated_in[h.option_names()[k]] = eps.empty() ? 0.0 : ended[k] / eps.size();
  }
  return rep;
}

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void set_timing(EvalReport& report, double started) {
  report.seconds = now_seconds() - started;
  report.steps_per_second = report.seconds > 0 ? report.steps / report.seconds : 0;
}

// ------------------------------------------------------------------ the trainer's evaluations

uint64_t Trainer::evaluation_seed() const { return Rng::derive(opt_.config["seed"], stream::kEvaluation); }

EvalReport Trainer::evaluate(uint32_t episodes, std::vector<Episode>* kept) {
  if (flat_) {
    if (kept) throw Error("a flat run has no decisions to keep");
    return evaluate_alone(*h_->master().env, *flat_, "flat", evaluation_seed(), episodes);
  }
  return evaluate_on(evaluation_seed(), episodes, kept);
}

EvalReport Trainer::evaluate_option(uint32_t skill, uint32_t episodes) {
  return evaluate_alone(*h_->master().env, *h_->master().options.at(skill), h_->option_names().at(skill),
                        Rng::derive(opt_.config["seed"], stream::kAlone), episodes);
}

// The hierarchy on episodes first_seed, first_seed + 1, ...: deterministic decisions and options.
EvalReport Trainer::evaluate_on(uint64_t first_seed, uint32_t episodes, std::vector<Episode>* kept) {
  require_at_least(episodes, 1, "evaluation episodes");
  const double started = now_seconds();
  std::vector<Episode> eps = this->episodes(first_seed, episodes, VolleyMode::evaluate);
  EvalReport rep = episodes_report(*h_, eps);
  set_timing(rep, started);
  if (kept) *kept = std::move(eps);
  return rep;
}

// One policy acting on the environment's own episodes, every step: the flat baseline, or an
// option on its own (pretrain.restarts).
EvalReport Trainer::evaluate_alone(Environment& env, Policy& policy, const std::string& name, uint64_t first_seed,
                                   uint32_t episodes) {
  require_at_least(episodes, 1, "evaluation episodes");
  std::vector<double> obs(h_->obs_dim()), metrics(h_->metric_names().size());
  EvalTally tally(h_->metric_names());
  const double started = now_seconds();
  uint32_t terminated = 0;
  for (uint32_t e = 0; e < episodes; ++e) {
    env.reset(first_seed + e, obs.data());
    const PolicyRun run = run_policy(env, policy, obs, {});
    terminated += run.terminated;
    env.metrics(metrics.data());
    tally.add(run.ret, run.steps, metrics);
  }
  EvalReport rep = tally.report();
  set_timing(rep, started);
  rep.option_share[name] = 1.0;
  rep.terminated_in[name] = static_cast<double>(terminated) / episodes;
  return rep;
}

}  // namespace hilorl

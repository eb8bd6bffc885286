#include "hilorl/core/sweep.hpp"

#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/error.hpp"

namespace hilorl {

namespace fs = std::filesystem;

namespace {

// The 97.5 % quantile of Student's t with n - 1 degrees of freedom (the normal's beyond 30).
double t975(size_t n) {
  static const double q[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                             2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                             2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  return n - 1 <= 30 ? q[n - 2] : 1.959963984540054;
}

MetricStat across(const std::vector<double>& xs) { return mean_interval(xs, xs.size() > 1 ? t975(xs.size()) : 0.0); }

std::string replace_seed(std::string text, uint64_t seed) {
  for (size_t at; (at = text.find("{seed}")) != std::string::npos;) text.replace(at, 6, std::to_string(seed));
  return text;
}

}  // namespace

std::vector<uint64_t> parse_seeds(const std::string& spec) {
  std::vector<uint64_t> seeds;
  auto number = [&](const std::string& part, const std::string& text) {
    size_t used = 0;
    unsigned long long v = 0;
    try {
      v = std::stoull(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (text.empty() || used != text.size() || text[0] == '-' || text[0] == '+')
      throw Error("--seeds: '" + part + "' is not a seed or a range of seeds (e.g. 0-4 or 0,3,7)");
    return static_cast<uint64_t>(v);
  };
  size_t start = 0;
  while (start <= spec.size()) {
    const size_t comma = std::min(spec.find(',', start), spec.size());
    const std::string part = spec.substr(start, comma - start);
    const size_t dash = part.find('-', 1);
    if (dash == std::string::npos) {
      seeds.push_back(number(part, part));
    } else {
      const uint64_t a = number(part, part.substr(0, dash)), b = number(part, part.substr(dash + 1));
      if (b < a) throw Error("--seeds: the range '" + part + "' runs backwards");
      if (b - a >= 10000) throw Error("--seeds: the range '" + part + "' has more than 10000 seeds");
      for (uint64_t s = a; s <= b; ++s) seeds.push_back(s);
    }
    start = comma + 1;
  }
  std::set<uint64_t> seen;
  for (uint64_t s : seeds)
    if (!seen.insert(s).second) throw Error("--seeds: seed " + std::to_string(s) + " is given twice");
  return seeds;
}

nlohmann::json SweepReport::to_json() const {
  nlohmann::json per = nlohmann::json::array(), m = nlohmann::json::object();
  for (size_t i = 0; i < runs.size(); ++i) {
    nlohmann::json r = {{"seed", seeds[i]}, {"mean_return", runs[i].ret.mean}, {"mean_length", runs[i].length.mean}};
    for (const auto& [k, v] : runs[i].metrics) r["metrics"][k] = v.mean;
    per.push_back(r);
  }
  for (const auto& [k, v] : metrics) m[k] = v.to_json();
  return {{"seeds", seeds}, {"runs", per}, {"across_seeds", {{"mean_return", ret.to_json()}, {"mean_length", length.to_json()}, {"metrics", m}}}};
}

SweepReport run_sweep(const Registry& registry, const SweepOptions& options) {
  if (options.seeds.empty()) throw Error("a sweep needs at least one seed");
  if (options.jobs < 1) throw Error("--jobs must be at least 1, got " + std::to_string(options.jobs));
  SweepReport rep;
  rep.seeds = options.seeds;
  rep.runs.resize(options.seeds.size());
  fs::create_directories(options.base.out_dir);
  std::atomic<size_t> next{0};
  std::mutex mutex;
  std::exception_ptr failed;
  auto work = [&] {
    for (size_t i; (i = next++) < options.seeds.size();) {
      try {
        TrainOptions o = options.base;
        const uint64_t seed = options.seeds[i];
        o.config["seed"] = seed;
        o.out_dir = options.base.out_dir + "/s" + std::to_string(seed);
        o.pool_dir = replace_seed(o.pool_dir, seed);
        o.resume = fs::exists(o.out_dir + "/checkpoint.bin");
        if (options.jobs > 1) o.progress = nullptr;
        rep.runs[i] = Trainer(registry, o).run();
        std::lock_guard<std::mutex> lock(mutex);
        if (options.finished) options.finished(seed, rep.runs[i]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failed) failed = std::current_exception();
        next = options.seeds.size();  // start no further runs
      }
    }
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < std::min<int>(options.jobs, static_cast<int>(options.seeds.size())); ++j) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  if (failed) std::rethrow_exception(failed);
  std::vector<double> rets, lens;
  std::map<std::string, std::vector<double>> per;
  for (const auto& r : rep.runs) {
    rets.push_back(r.ret.mean);
    lens.push_back(r.length.mean);
    for (const auto& [k, v] : r.metrics) per[k].push_back(v.mean);
  }
  rep.ret = across(rets);
  rep.length = across(lens);
  for (const auto& [k, xs] : per) rep.metrics[k] = across(xs);
  write_file_atomic(options.base.out_dir + "/sweep.json", rep.to_json().dump(2) + "\n");
  return rep;
}

}  // namespace hilorl

#include "hilorl/core/sweep.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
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

namespace {

// The per-seed numbers a sweep's report uses, from a run's eval.json (EvalReport::to_json); JSON
// keeps doubles exactly, so a report made from them is the one made in memory.
EvalReport eval_from_json(const nlohmann::json& j, const std::string& where) {
  const auto stat = [&](const nlohmann::json& s) {
    MetricStat m;
    m.mean = s.at("mean").get<double>();
    m.low = s.at("ci95").at(0).get<double>();
    m.high = s.at("ci95").at(1).get<double>();
    return m;
  };
  try {
    EvalReport r;
    r.episodes = j.at("episodes").get<uint32_t>();
    r.ret = stat(j.at("mean_return"));
    r.length = stat(j.at("mean_length"));
    for (const auto& [k, v] : j.at("metrics").items()) r.metrics[k] = stat(v);
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": not a run's evaluation (" + e.what() + ")");
  }
}

nlohmann::json read_json(const std::string& path) {
  const std::vector<uint8_t> text = read_file(path);
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": " + e.what());
  }
}

// Run i of the sweep (seed seeds[i] in out_dir/sS), continued if it has a checkpoint.
EvalReport run_one(const Registry& registry, const SweepOptions& options, size_t i, bool quiet) {
  TrainOptions o = options.base;
  const uint64_t seed = options.seeds[i];
  o.config["seed"] = seed;
  o.out_dir = options.base.out_dir + "/s" + std::to_string(seed);
  o.pool_dir = replace_seed(o.pool_dir, seed);
  o.resume = fs::exists(o.out_dir + "/checkpoint.bin");
  o.cluster = nullptr;  // a run is one rank's
  if (quiet) o.progress = nullptr;
  return Trainer(registry, o).run();
}

// Runs the indices `mine` on `jobs` threads; the first error stops the rest.
void run_local(const Registry& registry, const SweepOptions& options, const std::vector<size_t>& mine, int jobs,
               std::vector<EvalReport>& runs, std::mutex& mutex) {
  std::atomic<size_t> next{0};
  std::exception_ptr failed;
  auto work = [&] {
    for (size_t n; (n = next++) < mine.size();) {
      const size_t i = mine[n];
      try {
        EvalReport r = run_one(registry, options, i, jobs > 1);
        std::lock_guard<std::mutex> lock(mutex);
        runs[i] = std::move(r);
        if (options.finished) options.finished(options.seeds[i], runs[i]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!failed) failed = std::current_exception();
        next = mine.size();  // start no further runs
      }
    }
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < std::min<int>(jobs, static_cast<int>(mine.size())); ++j) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  if (failed) std::rethrow_exception(failed);
}

std::vector<uint8_t> bytes_of(const nlohmann::json& j) {
  const std::string s = j.dump();
  return {s.begin(), s.end()};
}
nlohmann::json json_of(const std::vector<uint8_t>& b) { return nlohmann::json::parse(b.begin(), b.end()); }

// The runs handed out by rank 0 as a work queue: each rank asks for a run when it has none, so
// runs of different lengths keep every rank busy. Rank 0 serves the queue on its main thread
// (the only one that calls MPI) and trains on another.
void run_queue(const Registry& registry, const SweepOptions& options, std::vector<EvalReport>& runs, std::mutex& mutex) {
  Cluster& c = *options.cluster;
  const size_t count = options.seeds.size();
  if (c.rank() != 0) {
    c.send(0, bytes_of({{"ready", true}}));
    for (;;) {
      const nlohmann::json m = json_of(c.receive(0, nullptr));
      if (!m.contains("run")) return;
      const size_t i = m["run"];
      nlohmann::json reply = {{"done", i}};
      try {
        reply["eval"] = run_one(registry, options, i, true).to_json();
      } catch (const std::exception& e) {
        reply["error"] = e.what();
      }
      c.send(0, bytes_of(reply));
    }
  }
  std::atomic<size_t> next{0};
  std::string failed;  // the first failure, named by its rank and seed
  std::exception_ptr local_failure;
  std::thread local([&] {
    for (size_t i; (i = next++) < count;) {
      try {
        EvalReport r = run_one(registry, options, i, true);
        std::lock_guard<std::mutex> lock(mutex);
        runs[i] = std::move(r);
        if (options.finished) options.finished(options.seeds[i], runs[i]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        local_failure = std::current_exception();
        next = count;
      }
    }
  });
  for (int serving = c.size() - 1; serving > 0;) {
    int from = -1;
    const nlohmann::json m = json_of(c.receive(-1, &from));
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (m.contains("done")) {
        const size_t i = m["done"];
        if (m.contains("error")) {
          if (failed.empty())
            failed = "seed " + std::to_string(options.seeds[i]) + " on rank " + std::to_string(from) + " of " +
                     std::to_string(c.size()) + ": " + m["error"].get<std::string>();
          next = count;
        } else {
          runs[i] = eval_from_json(m["eval"], "rank " + std::to_string(from) + "'s evaluation of seed " + std::to_string(options.seeds[i]));
          if (options.finished) options.finished(options.seeds[i], runs[i]);
        }
      }
    }
    const size_t i = next++;
    if (i < count) {
      c.send(from, bytes_of({{"run", i}}));
    } else {
      c.send(from, bytes_of({{"stop", true}}));
      --serving;
    }
  }
  local.join();
  if (!failed.empty()) throw Error(failed);
  if (local_failure) std::rethrow_exception(local_failure);
}

std::string shard_file(const std::string& out, uint32_t k, uint32_t n) {
  return out + "/shard-" + std::to_string(k) + "-of-" + std::to_string(n) + ".json";
}

// The report over every seed, written to out_dir/sweep.json.
SweepReport summary(const std::vector<uint64_t>& seeds, std::vector<EvalReport> runs, const std::string& out_dir) {
  SweepReport rep;
  rep.seeds = seeds;
  rep.runs = std::move(runs);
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
  write_file_atomic(out_dir + "/sweep.json", rep.to_json().dump(2) + "\n");
  return rep;
}

}  // namespace

Shard parse_shard(const std::string& spec) {
  const auto bad = [&](const std::string& why) {
    return Error("--shard '" + spec + "': " + why + " (K/N: the K-th of N slices, 1 <= K <= N, e.g. 1/4)");
  };
  const size_t slash = spec.find('/');
  if (slash == std::string::npos) throw bad("expected K/N");
  const auto number = [&](const std::string& t, const char* what) {
    size_t used = 0;
    unsigned long v = 0;
    try {
      v = std::stoul(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (t.empty() || used != t.size() || !std::isdigit(static_cast<unsigned char>(t[0])))
      throw bad(std::string(what) + " '" + t + "' is not a whole number");
    if (v > 100000) throw bad(std::string(what) + " " + t + " is more than 100000");
    return static_cast<uint32_t>(v);
  };
  Shard s{number(spec.substr(0, slash), "K"), number(spec.substr(slash + 1), "N")};
  if (s.count < 1) throw bad("N must be at least 1");
  if (s.index < 1 || s.index > s.count)
    throw bad("K is " + std::to_string(s.index) + ", outside 1 to " + std::to_string(s.count));
  return s;
}

SweepReport run_sweep(const Registry& registry, const SweepOptions& options) {
  if (options.seeds.empty()) throw Error("a sweep needs at least one seed");
  if (options.jobs < 1) throw Error("--jobs must be at least 1, got " + std::to_string(options.jobs));
  const size_t count = options.seeds.size();
  const bool queue = options.cluster && options.cluster->size() > 1;
  if (queue && options.shard.count > 1)
    throw Error("--shard runs a slice of the sweep without MPI; under mpirun the ranks share the whole sweep");
  if (queue && options.jobs > 1)
    throw Error("--jobs " + std::to_string(options.jobs) +
                ": under mpirun each rank trains one run at a time (use more ranks, or --workers for threads in a run)");
  if (!queue || options.cluster->rank() == 0) fs::create_directories(options.base.out_dir);
  std::vector<EvalReport> runs(count);
  std::mutex mutex;
  if (queue) {
    run_queue(registry, options, runs, mutex);
    if (options.cluster->rank() != 0) return SweepReport{};  // rank 0 has the report
    return summary(options.seeds, std::move(runs), options.base.out_dir);
  }
  const Shard& sh = options.shard;
  std::vector<size_t> mine;
  for (size_t i = 0; i < count; ++i)
    if (i % sh.count == sh.index - 1) mine.push_back(i);
  run_local(registry, options, mine, options.jobs, runs, mutex);
  if (sh.count == 1) return summary(options.seeds, std::move(runs), options.base.out_dir);
  // A slice: its runs are in their folders; the shard file says which it ran, of which sweep.
  std::vector<uint64_t> done;
  SweepReport rep;
  for (size_t i : mine) done.push_back(options.seeds[i]), rep.seeds.push_back(options.seeds[i]), rep.runs.push_back(runs[i]);
  const nlohmann::json j = {{"shard", sh.index}, {"shards", sh.count}, {"seeds", options.seeds}, {"ran", done}};
  write_file_atomic(shard_file(options.base.out_dir, sh.index, sh.count), j.dump(2) + "\n");
  return rep;
}

SweepReport summarise_sweep(const std::string& out_dir) {
  // The shard files say how many slices the sweep had and which seeds; every slice must be there.
  std::vector<std::string> files;
  if (fs::is_directory(out_dir))
    for (const auto& e : fs::directory_iterator(out_dir)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("shard-", 0) == 0 && name.size() > 5 && name.substr(name.size() - 5) == ".json") files.push_back(e.path().string());
    }
  if (files.empty())
    throw Error("--summarise " + out_dir + ": no shard files (shard-K-of-N.json) there; run hilorl sweep --shard K/N --out " +
                out_dir + " for every K first");
  std::sort(files.begin(), files.end());
  const nlohmann::json first = read_json(files[0]);
  const uint32_t n = first.value("shards", 0u);
  const std::vector<uint64_t> seeds = first.at("seeds").get<std::vector<uint64_t>>();
  std::set<uint64_t> ran;
  for (uint32_t k = 1; k <= n; ++k) {
    const std::string f = shard_file(out_dir, k, n);
    if (!fs::exists(f))
      throw Error("--summarise " + out_dir + ": shard " + std::to_string(k) + " of " + std::to_string(n) + " is missing (no " + f +
                  "): has hilorl sweep --shard " + std::to_string(k) + "/" + std::to_string(n) + " finished?");
    const nlohmann::json j = read_json(f);
    if (j.at("seeds").get<std::vector<uint64_t>>() != seeds)
      throw Error(f + " belongs to another sweep: its seeds differ from " + shard_file(out_dir, 1, n) + "'s");
    for (uint64_t s : j.at("ran").get<std::vector<uint64_t>>()) ran.insert(s);
  }
  for (const auto& f : files)
    if (read_json(f).value("shards", 0u) != n)
      throw Error("--summarise " + out_dir + ": " + f + " is of a sweep in another number of shards than " + std::to_string(n) +
                  "; remove the stale shard files");
  std::vector<EvalReport> runs;
  for (uint64_t s : seeds) {
    if (!ran.count(s)) throw Error("--summarise " + out_dir + ": no shard ran seed " + std::to_string(s));
    const std::string e = out_dir + "/s" + std::to_string(s) + "/eval.json";
    if (!fs::exists(e)) throw Error("--summarise " + out_dir + ": " + e + " is missing (gather the run folders into " + out_dir + ")");
    runs.push_back(eval_from_json(read_json(e), e));
  }
  return summary(seeds, std::move(runs), out_dir);
}

}  // namespace hilorl

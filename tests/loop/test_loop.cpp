// The hierarchical loop end to end on env.waypoints (reach A, then B): learning, determinism
// across worker counts, bit-for-bit resume, and checkpoint integrity.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "hilorl/core/automaton.hpp"
#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/ppo.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/sweep.hpp"
#include "hilorl/core/trainer.hpp"
#include "hilorl/core/volley.hpp"

using namespace hilorl;
namespace fs = std::filesystem;

namespace {

Registry& registry() {
  static Registry r = [] {
    Registry reg;
    reg.load_search_path();
    return reg;
  }();
  return r;
}

std::string tmpdir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("hilorl-loop-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// A small, fast configuration for the mechanics tests.
TrainOptions small(const std::string& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> sets = {"pretrain.steps=1500",   "pretrain.eval_every=500", "planner_training.epochs=4",
                                   "planner_training.episodes=6", "joint.epochs=3", "joint.episodes=4",
                                   "eval.episodes=10"};
  sets.insert(sets.end(), extra.begin(), extra.end());
  TrainOptions o;
  o.config = resolve_run_config("env.waypoints", "", sets);
  o.out_dir = out;
  return o;
}

}  // namespace

TEST(Loop, FullPipelineSolvesWaypoints) {
  TrainOptions o;
  o.config = resolve_run_config("env.waypoints", "", {"seed=0"});
  o.out_dir = tmpdir("full");
  Trainer t(registry(), o);
  EvalReport r = t.run();
  EXPECT_GE(r.metrics.at("success").mean, 0.95);
  EXPECT_EQ(r.episodes, 100u);
  // waypoints terminates exactly on success (at B), so the episodes that terminated are the
  // successes, and the option acting then is go_to_b.
  EXPECT_NEAR(r.terminated_in.at("go_to_a") + r.terminated_in.at("go_to_b"), r.metrics.at("success").mean, 1e-12);
  EXPECT_GE(r.terminated_in.at("go_to_b"), 0.9);
  // The run directory holds the resolved config, the metrics per epoch, the pool and the evaluation.
  for (const char* f : {"config.json", "metrics.csv", "checkpoint.bin", "eval.json", "pretrained/pool.json"})
    EXPECT_TRUE(fs::exists(o.out_dir + "/" + f)) << f;
  std::string csv = slurp(o.out_dir + "/metrics.csv");
  EXPECT_NE(csv.find("pretrain/go_to_a"), std::string::npos);
  EXPECT_NE(csv.find("\nplanner,"), std::string::npos);
  EXPECT_NE(csv.find("\njoint,"), std::string::npos);
  fs::remove_all(o.out_dir);
}

TEST(Loop, SameSeedSameMetricsWithOneAndTwoWorkers) {
  std::string a = tmpdir("w1"), b = tmpdir("w2");
  Trainer(registry(), small(a, {"workers=1"})).run();
  Trainer(registry(), small(b, {"workers=2"})).run();
  std::string ca = slurp(a + "/metrics.csv"), cb = slurp(b + "/metrics.csv");
  EXPECT_FALSE(ca.empty());
  EXPECT_EQ(ca, cb);
  // eval.json carries timing, so compare what is not time.
  auto ea = nlohmann::json::parse(slurp(a + "/eval.json")), eb = nlohmann::json::parse(slurp(b + "/eval.json"));
  EXPECT_EQ(ea["metrics"], eb["metrics"]);
  EXPECT_EQ(ea["mean_return"], eb["mean_return"]);
  // A different seed gives a different run.
  std::string c = tmpdir("s1");
  Trainer(registry(), small(c, {"seed=1"})).run();
  EXPECT_NE(slurp(c + "/metrics.csv"), ca);
  for (auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(Loop, EveryStageGivesTheNumbersOfOneWorkerOnAnyNumberOfWorkers) {
  // The workers pre-train skills side by side and a skill's restarts speculatively (go_to_b
  // waits for go_to_a, which hands over to it), and share the rollouts, validations and the
  // evaluation: the run is the one of one worker, row for row, for 1, 2 and 3 workers.
  const std::vector<std::string> sets = {"pretrain.success=2", "pretrain.eval_episodes=5", "pretrain.restarts=2",
                                         "pretrain.restart_episodes=5", R"(pretrain.handover={"go_to_b": ["go_to_a"]})",
                                         "pretrain.handover_share=0.5", "joint.select.episodes=6", "joint.select.restarts=2",
                                         "joint.epochs=2"};
  std::map<int, std::string> csv;
  std::map<int, nlohmann::json> eval;
  for (int workers : {1, 3, 2}) {
    std::vector<std::string> with = sets;
    with.push_back("workers=" + std::to_string(workers));
    const std::string d = tmpdir("workers-" + std::to_string(workers));
    Trainer(registry(), small(d, with)).run();
    csv[workers] = slurp(d + "/metrics.csv");
    eval[workers] = nlohmann::json::parse(slurp(d + "/eval.json"));
    fs::remove_all(d);
  }
  EXPECT_NE(csv[1].find("pretrain/go_to_b"), std::string::npos);
  EXPECT_NE(csv[1].find("\njoint,"), std::string::npos);
  for (int workers : {2, 3}) {
    EXPECT_EQ(csv[workers], csv[1]) << workers << " workers";
    EXPECT_EQ(eval[workers]["metrics"], eval[1]["metrics"]) << workers << " workers";
    EXPECT_EQ(eval[workers]["mean_return"], eval[1]["mean_return"]) << workers << " workers";
  }
}

TEST(Loop, PreTrainingKeepsTheBestEvaluatedPolicy) {
  // With an unreachable target every skill trains its whole budget; with keep_best the pool holds
  // the policy of its best evaluation (the last of equals), without it the last policy.
  bool some_skill_peaked_early = false;
  for (bool keep : {false, true}) {
    std::string d = tmpdir(keep ? "best" : "last");
    // (With these, go_to_b evaluates 1.0 after 1250 steps and 0.8 after 1500.)
    TrainOptions o = small(d, {"seed=5", "pretrain.eval_every=250", "pretrain.eval_episodes=5", "pretrain.success=2",
                               std::string("pretrain.keep_best=") + (keep ? "true" : "false")});
    o.pretrain_only = true;
    Trainer t(registry(), o);
    t.run();
    std::istringstream csv(slurp(d + "/metrics.csv"));
    std::string line;
    std::getline(csv, line);
    std::vector<std::string> header;
    for (std::istringstream h(line); std::getline(h, line, ',');) header.push_back(line);
    const size_t col = std::find(header.begin(), header.end(), "skill_success") - header.begin();
    ASSERT_LT(col, header.size());
    std::map<std::string, std::vector<double>> evals;  // per skill, in order
    for (std::string row; std::getline(csv, row);) {
      std::vector<std::string> f;
      for (std::istringstream r(row); std::getline(r, line, ',');) f.push_back(line);
      if (f[0].rfind("pretrain/", 0) == 0) evals[f[0].substr(9)].push_back(std::stod(f[col]));
    }
    const auto& names = t.hierarchy().option_names();
    for (uint32_t k = 0; k < names.size(); ++k) {
      const std::vector<double>& e = evals.at(names[k]);
      ASSERT_EQ(e.size(), 6u) << names[k];
      const double best = *std::max_element(e.begin(), e.end());
      if (best > e.back()) some_skill_peaked_early = true;
      EXPECT_NEAR(t.skill_success(k, o.config["pretrain"]["eval_episodes"]), keep ? best : e.back(), 1e-12) << names[k];
    }
    fs::remove_all(d);
  }
  EXPECT_TRUE(some_skill_peaked_early);  // else the test could not tell the two apart
}

// The CSV's rows, each split into cells, and the header's column index of `name`.
std::vector<std::vector<std::string>> csv_rows(const std::string& path, const std::string& name, size_t& col) {
  std::istringstream csv(slurp(path));
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(csv, line);) {
    std::vector<std::string> cells;
    std::istringstream r(line);
    for (std::string c; std::getline(r, c, ',');) cells.push_back(c);
    if (line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  col = std::find(rows[0].begin(), rows[0].end(), name) - rows[0].begin();
  rows.erase(rows.begin());
  return rows;
}

TEST(Loop, PreTrainingRestartsASkillThatMissesItsTargetAndKeepsItsBestRun) {
  // With an unreachable target every skill trains its budget 3 times from its start; each run
  // ends with the option acting alone on 10 of the environment's episodes, and the pool holds
  // the run with the best mean return (the last of equals). The first run is pre-training
  // without restarts, evaluation for evaluation.
  const std::vector<std::string> base = {"pretrain.success=2", "pretrain.eval_episodes=5"};
  std::vector<std::string> three = base;
  three.insert(three.end(), {"pretrain.restarts=3", "pretrain.restart_episodes=10"});
  std::string a = tmpdir("pre-1"), b = tmpdir("pre-3");
  TrainOptions oa = small(a, base), ob = small(b, three);
  oa.pretrain_only = ob.pretrain_only = true;
  Trainer(registry(), oa).run();
  Trainer t(registry(), ob);
  t.run();
  size_t sc = 0, ac = 0;
  const auto one = csv_rows(a + "/metrics.csv", "skill_success", sc);
  const auto rows = csv_rows(b + "/metrics.csv", "alone_return", ac);
  const auto& names = t.hierarchy().option_names();
  bool kept_earlier = false;
  for (uint32_t k = 0; k < names.size(); ++k) {
    std::vector<std::vector<std::string>> mine, first;
    for (const auto& r : rows) if (r[0] == "pretrain/" + names[k]) mine.push_back(r);
    for (const auto& r : one) if (r[0] == "pretrain/" + names[k]) first.push_back(r);
    ASSERT_EQ(first.size(), 3u) << names[k];  // 1500 steps, evaluated every 500
    ASSERT_EQ(mine.size(), 9u) << names[k];
    if (k == 0) {  // later skills see other episodes: the first one's restarts used some
      for (size_t i = 0; i < 3; ++i) EXPECT_EQ(mine[i][sc], first[i][sc]) << names[k] << " evaluation " << i;
    }
    std::vector<double> runs;
    for (size_t i = 0; i < mine.size(); ++i) {
      EXPECT_EQ(mine[i][ac].empty(), i % 3 != 2) << names[k] << " row " << i;
      if (i % 3 == 2) runs.push_back(std::stod(mine[i][ac]));
    }
    const size_t best = 2 - (std::max_element(runs.rbegin(), runs.rend()) - runs.rbegin());
    if (best < 2) kept_earlier = true;
    EXPECT_NEAR(t.evaluate_option(k, 10).ret.mean, runs[best], 1e-8 * (1 + std::abs(runs[best]))) << names[k];
  }
  EXPECT_TRUE(kept_earlier) << "not vacuous: some skill keeps a run before its last";
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Loop, ModelSelectionEndsAStageWithItsBestValidatedComponents) {
  // Validated every second epoch in both stages: each stage ends with the components of its
  // best validation (the later of equals), which is the state a run cut short at that epoch
  // ends with. So the selecting run's evaluation is that shorter run's.
  const std::vector<std::string> sel = {"planner_training.epochs=8", "joint.epochs=6",          "planner_training.select.episodes=10",
                                        "joint.select.episodes=10",  "planner_training.select.every=2", "joint.select.every=2"};
  std::string a = tmpdir("select");
  Trainer(registry(), small(a, sel)).run();
  size_t col = 0;
  const auto rows = csv_rows(a + "/metrics.csv", "val_return", col);
  std::map<std::string, std::pair<uint32_t, double>> best;  // stage -> (epoch, score)
  std::map<std::string, uint32_t> validated;
  for (const auto& r : rows) {
    if (r[0] != "planner" && r[0] != "joint") continue;
    ASSERT_LT(col, r.size());
    const uint32_t epoch = std::stoul(r[1]);
    EXPECT_EQ(r[col].empty(), epoch % 2 != 0) << r[0] << " epoch " << epoch;
    if (r[col].empty()) continue;
    ++validated[r[0]];
    const double v = std::stod(r[col]);
    if (!best.count(r[0]) || v >= best[r[0]].second) best[r[0]] = {epoch, v};
  }
  EXPECT_EQ(validated["planner"], 4u);
  EXPECT_EQ(validated["joint"], 3u);
  const uint32_t pe = best["planner"].first, je = best["joint"].first;
  // The planner stage's choice, then the joint stage's from there.
  std::vector<std::string> cut = sel;
  cut[0] = "planner_training.epochs=" + std::to_string(pe);
  cut[1] = "joint.epochs=" + std::to_string(je);
  std::string b = tmpdir("select-cut");
  Trainer(registry(), small(b, cut)).run();
  auto ea = nlohmann::json::parse(slurp(a + "/eval.json")), eb = nlohmann::json::parse(slurp(b + "/eval.json"));
  EXPECT_EQ(ea["metrics"], eb["metrics"]);
  EXPECT_EQ(ea["mean_return"], eb["mean_return"]);
  // Not vacuous: some stage kept an earlier epoch than its last.
  EXPECT_TRUE(pe < 8 || je < 6) << "planner kept " << pe << ", joint " << je;
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Loop, ModelSelectionWithBoundsKeepsTheBestValidationWithinThem) {
  // select.at_most / at_least: a validation within the bounds beats any outside them; outside
  // all of them, the smallest shortfall wins. Selection does not change what a stage trains, so
  // an unbounded run's validations say what a bounded run keeps; a run cut at that epoch, whose
  // joint stage then trains the same, proves it.
  // A seed whose validations differ in steps (most at this budget end every episode at 60).
  const std::string seed = "seed=5";
  const std::vector<std::string> sel = {seed, "planner_training.epochs=8", "planner_training.select.episodes=10",
                                        "planner_training.select.every=2"};
  std::string a = tmpdir("bounds");
  Trainer(registry(), small(a, sel)).run();
  size_t rc = 0, sc = 0;
  const auto rows = csv_rows(a + "/metrics.csv", "val_return", rc);
  csv_rows(a + "/metrics.csv", "val_m_steps", sc);
  struct Val { uint32_t epoch; double ret, steps; };
  std::vector<Val> v;
  for (const auto& r : rows)
    if (r[0] == "planner" && !r[rc].empty()) v.push_back({uint32_t(std::stoul(r[1])), std::stod(r[rc]), std::stod(r[sc])});
  ASSERT_EQ(v.size(), 4u);
  const auto kept = [&](const std::string& side, double bound) {  // the rule, written out
    const Val* best = nullptr;
    double best_short = 0;
    for (const Val& x : v) {
      const double short_by = std::max(0.0, side == "at_most" ? x.steps - bound : bound - x.steps);
      if (!best || short_by < best_short || (short_by == best_short && x.ret >= best->ret)) best = &x, best_short = short_by;
    }
    return best->epoch;
  };
  const Val& top = *std::max_element(v.begin(), v.end(), [](const Val& x, const Val& y) { return x.ret < y.ret; });
  double lo = v[0].steps, hi = v[0].steps;
  for (const Val& x : v) lo = std::min(lo, x.steps), hi = std::max(hi, x.steps);
  ASSERT_LT(lo, hi) << "the validations should differ in steps";
  // A bound the best return breaks, and one every validation breaks (steps are means over 10
  // episodes, multiples of 0.1: the bounds sit between them, clear of the CSV's rounding).
  const std::string side = top.steps > lo ? "at_most" : "at_least";
  const double within = side == "at_most" ? lo + 0.05 : hi - 0.05, beyond = side == "at_most" ? lo - 1 : hi + 1;
  for (double bound : {within, beyond}) {
    const uint32_t epoch = kept(side, bound);
    if (bound == within) {
      EXPECT_NE(epoch, kept(side, side == "at_most" ? hi : lo)) << "not vacuous: the bound moves the choice";
    }
    std::vector<std::string> bounded = sel;
    bounded.push_back("planner_training.select." + side + ".steps=" + std::to_string(bound));
    const std::vector<std::string> cut = {seed, "planner_training.epochs=" + std::to_string(epoch)};  // and no selection
    std::string b = tmpdir("bounds-b"), c = tmpdir("bounds-c");
    Trainer(registry(), small(b, bounded)).run();
    Trainer(registry(), small(c, cut)).run();
    // The joint stage starts from the kept planner: its training rows (returns, losses, from
    // column 4 on; the counters before differ by the planner epochs run) are the cut run's.
    const auto joint_rows = [](const std::string& dir) {
      size_t col = 0;
      std::vector<std::vector<std::string>> out;
      for (auto r : csv_rows(dir + "/metrics.csv", "mean_return", col))
        if (r[0] == "joint") out.emplace_back(r.begin() + col, r.end());
      return out;
    };
    EXPECT_EQ(joint_rows(b), joint_rows(c)) << side << " " << bound << ": keeps epoch " << epoch;
    EXPECT_FALSE(joint_rows(b).empty());
    fs::remove_all(b);
    fs::remove_all(c);
  }
  fs::remove_all(a);
}

TEST(Loop, RestartsRunTheStageAgainFromItsStartAndKeepTheBestValidation) {
  // Three runs of the joint stage from the planner stage's end, each validated at its end: the
  // first is the joint stage without restarts, epoch for epoch, the others see other episodes;
  // the stage ends in the state of the best of the three validations.
  const std::vector<std::string> one = {"joint.epochs=2", "joint.select.episodes=10", "joint.select.every=2"};
  std::vector<std::string> three = one;
  three.push_back("joint.select.restarts=3");
  std::string a = tmpdir("restarts-1"), b = tmpdir("restarts-3");
  Trainer(registry(), small(a, one)).run();
  Trainer(registry(), small(b, three)).run();
  size_t col = 0;
  const auto ra = csv_rows(a + "/metrics.csv", "val_return", col), rb = csv_rows(b + "/metrics.csv", "val_return", col);
  std::vector<std::vector<std::string>> joint_a, joint_b;
  for (const auto& r : ra) if (r[0] == "joint") joint_a.push_back(r);
  for (const auto& r : rb) if (r[0] == "joint") joint_b.push_back(r);
  ASSERT_EQ(joint_a.size(), 2u);
  ASSERT_EQ(joint_b.size(), 6u);
  for (size_t i = 0; i < 2; ++i) EXPECT_EQ(joint_a[i], joint_b[i]);
  std::vector<double> v;
  for (size_t i = 1; i < 6; i += 2) v.push_back(std::stod(joint_b[i][col]));
  EXPECT_TRUE(v[0] != v[1] || v[1] != v[2]) << "the restarts should see other episodes";
  const size_t kept = 2 - (std::max_element(v.rbegin(), v.rend()) - v.rbegin());  // the latest of equals
  EXPECT_LT(kept, 2u) << "not vacuous: the kept restart is not the last one";
  // With only restarts up to the kept one, that one is the last and nothing is restored: the
  // same final state, so the same evaluation.
  std::string c = tmpdir("restarts-k");
  std::vector<std::string> upto = one;
  upto.push_back("joint.select.restarts=" + std::to_string(kept + 1));
  Trainer(registry(), small(c, upto)).run();
  auto eb = nlohmann::json::parse(slurp(b + "/eval.json")), ec = nlohmann::json::parse(slurp(c + "/eval.json"));
  EXPECT_EQ(eb["metrics"], ec["metrics"]);
  EXPECT_EQ(eb["mean_return"], ec["mean_return"]);
  for (auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(Loop, SweepRunsEachSeedAsItsOwnRunWithAnyNumberOfJobs) {
  // Each seed's run is the run `train --seed S` makes, whether the runs go one at a time or two
  // at once; the across-seed numbers are the mean of the runs' means with a t interval; and a
  // sweep over finished runs only evaluates them again.
  std::map<int, std::string> sweep_json;
  for (int jobs : {1, 2}) {
    SweepOptions o;
    o.base = small(tmpdir("sweep-" + std::to_string(jobs)));
    o.seeds = parse_seeds("3,1-2");
    o.jobs = jobs;
    uint32_t finished = 0;
    o.finished = [&](uint64_t, const EvalReport&) { ++finished; };
    const SweepReport r = run_sweep(registry(), o);
    EXPECT_EQ(finished, 3u);
    ASSERT_EQ(r.runs.size(), 3u);
    EXPECT_EQ(r.seeds, (std::vector<uint64_t>{3, 1, 2}));
    sweep_json[jobs] = slurp(o.base.out_dir + "/sweep.json");
    double sum = 0;
    std::vector<double> s;
    for (const auto& run : r.runs) s.push_back(run.metrics.at("success").mean), sum += s.back();
    const double mean = sum / 3;
    EXPECT_NEAR(r.metrics.at("success").mean, mean, 1e-12);
    double var = 0;
    for (double x : s) var += (x - mean) * (x - mean);
    EXPECT_NEAR(r.metrics.at("success").high - mean, 4.303 * std::sqrt(var / 2 / 3), 1e-9);  // t(0.975, 2 df)
    if (jobs == 2) {
      std::string alone = tmpdir("sweep-alone");
      TrainOptions one = small(alone, {"seed=1"});
      Trainer(registry(), one).run();
      EXPECT_EQ(slurp(alone + "/metrics.csv"), slurp(o.base.out_dir + "/s1/metrics.csv"));
      EXPECT_EQ(nlohmann::json::parse(slurp(alone + "/eval.json"))["metrics"],
                nlohmann::json::parse(slurp(o.base.out_dir + "/s1/eval.json"))["metrics"]);
      fs::remove_all(alone);
      const std::string csv = slurp(o.base.out_dir + "/s2/metrics.csv");
      const SweepReport again = run_sweep(registry(), o);
      EXPECT_EQ(slurp(o.base.out_dir + "/s2/metrics.csv"), csv);  // nothing trained again
      EXPECT_EQ(again.metrics.at("success").mean, r.metrics.at("success").mean);
    }
    fs::remove_all(o.base.out_dir);
  }
  EXPECT_EQ(sweep_json[1], sweep_json[2]);
  EXPECT_THROW(parse_seeds("0-"), Error);
  EXPECT_THROW(parse_seeds("4-2"), Error);
  EXPECT_THROW(parse_seeds("1,1"), Error);
  EXPECT_THROW(parse_seeds("a"), Error);
  EXPECT_EQ(parse_seeds("7"), (std::vector<uint64_t>{7}));
  try {
    parse_seeds("0,x-3");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "--seeds: 'x-3' is not a seed or a range of seeds (e.g. 0-4 or 0,3,7)");
  }
}

// The error a trainer made with small()'s config and `sets` throws (named when it is made, before
// any stage runs), or "no error".
std::string trainer_error(const std::string& name, const std::vector<std::string>& sets) {
  const std::string d = tmpdir(name);
  std::string message = "no error";
  try {
    Trainer(registry(), small(d, sets));
  } catch (const Error& e) {
    message = e.what();
  }
  fs::remove_all(d);
  return message;
}

TEST(Loop, SelectionAndRestartConfigErrorsNameTheKey) {
  // Named when the trainer is made, before any stage runs.
  const auto message = [](std::vector<std::string> sets) { return trainer_error("select-bad", sets); };
  const std::string known = "(one of \"return\", \"length\", \"success\", \"visited_a\", \"has_key\", \"steps\")";
  EXPECT_EQ(message({"joint.select.episodes=5", "joint.select.by=speed"}),
            "config key 'joint.select.by' names \"speed\", which env.waypoints does not measure " + known);
  EXPECT_EQ(message({"joint.select.episodes=5", "joint.select.at_most.crashed=0.1"}),
            "config key 'joint.select.at_most' names \"crashed\", which env.waypoints does not measure " + known);
  EXPECT_EQ(message({"joint.select.episodes=5", "joint.select.at_least.steps=\"many\""}),
            "config key 'joint.select.at_least.steps' must be a number, got \"many\"");
  EXPECT_EQ(message({"joint.select.by=speed"}),  // named even while nothing is validated
            "config key 'joint.select.by' names \"speed\", which env.waypoints does not measure " + known);
  EXPECT_EQ(message({"planner_training.select.every=0"}),
            "config key 'planner_training.select.every' is 0, outside its allowed range >= 1");
  EXPECT_EQ(message({"pretrain.restarts=0"}), "config key 'pretrain.restarts' is 0, outside its allowed range >= 1");
  EXPECT_EQ(message({"pretrain.restarts=2", "pretrain.keep_best=true"}),
            "config keys 'pretrain.restarts' and 'pretrain.keep_best' exclude each other: a skill keeps its best run or "
            "its best evaluation, not both");
  EXPECT_EQ(message({"pretrain.restarts=2", "pretrain.restart_episodes=0"}),
            "config key 'pretrain.restart_episodes' must be at least 1: the best run is chosen on them");
  EXPECT_EQ(message({"joint.select.restarts=2"}),
            "config key 'joint.select.restarts' is 2, but 'joint.select.episodes' is 0: the best run is chosen by validation");
}

TEST(Loop, PreTrainingStartsASkillWhereItsPredecessorsHandOver) {
  // pretrain.handover: go_to_b's episodes start where the learned go_to_a leaves the task's
  // episode. Their steps count as environment steps, beside go_to_b's own; a share of 0 is the
  // run without it, bit for bit; the same seed gives the same run.
  auto pretrain_rows = [](const std::string& dir) {
    size_t col = 0;
    auto rows = csv_rows(dir + "/metrics.csv", "env_steps", col);
    std::vector<std::pair<std::string, double>> out;
    for (const auto& r : rows)
      if (r[0].rfind("pretrain/", 0) == 0) out.emplace_back(r[0], std::stod(r[col]));
    return out;
  };
  auto run = [](const std::string& name, std::vector<std::string> sets) {
    std::string d = tmpdir(name);
    sets.insert(sets.end(), {"pretrain.success=2", "pretrain.eval_episodes=5"});
    TrainOptions o = small(d, sets);
    o.pretrain_only = true;
    Trainer t(registry(), o);
    t.run();
    return d;
  };
  const std::string chain = R"(pretrain.handover={"go_to_b": ["go_to_a"]})";
  const std::string none = run("ho-none", {}), zero = run("ho-zero", {chain, "pretrain.handover_share=0"});
  const std::string all = run("ho-all", {chain, "pretrain.handover_share=1"}),
                    again = run("ho-again", {chain, "pretrain.handover_share=1"});
  EXPECT_EQ(slurp(zero + "/metrics.csv"), slurp(none + "/metrics.csv"));
  EXPECT_EQ(slurp(again + "/metrics.csv"), slurp(all + "/metrics.csv"));
  const auto base = pretrain_rows(none), handed = pretrain_rows(all);
  ASSERT_EQ(base.size(), handed.size());
  // Three evaluations (every 500 of 1500 steps) per skill; go_to_a's rows are the same run.
  ASSERT_EQ(base.size(), 6u);
  for (size_t i = 0; i < base.size(); ++i) {
    const double own = base[i].second - (i ? base[i - 1].second : 0);
    const double with = handed[i].second - (i ? handed[i - 1].second : 0);
    EXPECT_EQ(own, 500) << base[i].first << " " << i;
    if (base[i].first == "pretrain/go_to_a")
      EXPECT_EQ(with, own) << i;
    else
      EXPECT_GT(with, own) << i;  // go_to_a's steps to A, before each of go_to_b's episodes
  }
  for (const auto& d : {none, zero, all, again}) fs::remove_all(d);
}

TEST(Loop, HandOverConfigErrorsNameTheKey) {
  const auto message = [](std::vector<std::string> sets) { return trainer_error("ho-bad", sets); };
  const std::string skills = "(the skills: go_to_a, go_to_b)";
  EXPECT_EQ(message({R"(pretrain.handover={"go_to_c": ["go_to_a"]})"}),
            "config key 'pretrain.handover': no skill 'go_to_c' " + skills);
  EXPECT_EQ(message({R"(pretrain.handover={"go_to_b": ["go_to_x"]})"}),
            "config key 'pretrain.handover.go_to_b': no skill 'go_to_x' " + skills);
  EXPECT_EQ(message({R"(pretrain.handover={"go_to_a": ["go_to_b"]})"}),
            "config key 'pretrain.handover.go_to_a': 'go_to_b' pre-trains after 'go_to_a', so it cannot hand over to it");
  EXPECT_EQ(message({R"(pretrain.handover={"go_to_b": "go_to_a"})"}),
            "config key 'pretrain.handover.go_to_b': expected a non-empty list of skill names, got \"go_to_a\"");
  EXPECT_EQ(message({R"(pretrain.handover={"go_to_b": []})"}),
            "config key 'pretrain.handover.go_to_b': expected a non-empty list of skill names, got []");
  EXPECT_EQ(message({"pretrain.handover_share=1.5"}),
            "config key 'pretrain.handover_share' is 1.5, outside its allowed range [0, 1]");
}

TEST(Loop, InterruptThenResumeIsBitForBit) {
  // Interrupted in the planner stage, in pre-training while a best-evaluated policy is kept
  // (go_to_b has peaked at its second-to-last evaluation, see the test above), in a skill's
  // second pre-training run (pretrain.restarts) while its first is kept, and in the joint
  // stage's second run (select.restarts) while model selection holds a kept state.
  const std::vector<std::string> keeping = {"seed=5", "pretrain.eval_every=250", "pretrain.eval_episodes=5", "pretrain.success=2"};
  const std::vector<std::string> restarting = {"pretrain.success=2", "pretrain.eval_episodes=5", "pretrain.restarts=3",
                                               "pretrain.restart_episodes=10"};
  struct Cut {
    const char* stage;
    uint32_t epoch;
    std::vector<std::string> sets;
  };
  const std::vector<std::string> selecting = {"joint.epochs=3", "joint.select.episodes=10", "joint.select.every=2",
                                              "joint.select.restarts=2"};
  for (const Cut& at : {Cut{"planner", 2, {}}, Cut{"pretrain/go_to_b", 5, keeping}, Cut{"pretrain/go_to_a", 5, restarting},
                        Cut{"joint", 4, selecting}}) {
    std::string ref = tmpdir("ref"), cut = tmpdir("cut");
    Trainer(registry(), small(ref, at.sets)).run();
    std::atomic<bool> stop{false};
    TrainOptions o = small(cut, at.sets);
    o.interrupt = &stop;
    o.progress = [&](const Progress& p) {
      if (p.stage == at.stage && p.epoch == at.epoch) stop = true;
    };
    EXPECT_THROW(Trainer(registry(), o).run(), Interrupted) << at.stage;
    EXPECT_TRUE(fs::exists(cut + "/checkpoint.bin"));
    TrainOptions r = small(cut, at.sets);
    r.resume = true;
    Trainer(registry(), r).run();
    EXPECT_EQ(slurp(cut + "/metrics.csv"), slurp(ref + "/metrics.csv")) << at.stage;
    auto ea = nlohmann::json::parse(slurp(ref + "/eval.json")), eb = nlohmann::json::parse(slurp(cut + "/eval.json"));
    EXPECT_EQ(ea["metrics"], eb["metrics"]) << at.stage;
    fs::remove_all(ref);
    fs::remove_all(cut);
  }
}

TEST(Loop, TruncatedOrCorruptedCheckpointIsAnErrorThatSaysSo) {
  std::string d = tmpdir("corrupt");
  Trainer(registry(), small(d, {"joint.epochs=1", "planner_training.epochs=1"})).run();
  const std::string ck = d + "/checkpoint.bin";
  std::vector<uint8_t> good = read_file(ck);
  auto expect_error = [&](const std::vector<uint8_t>& bytes, const std::string& what) {
    write_file_atomic(ck, bytes.data(), bytes.size());
    TrainOptions o = small(d, {"joint.epochs=1", "planner_training.epochs=1"});
    o.resume = true;
    try {
      Trainer t(registry(), o);
      ADD_FAILURE() << "no error for " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(ck), std::string::npos) << e.what();
    }
  };
  std::vector<uint8_t> truncated(good.begin(), good.begin() + good.size() / 2);
  expect_error(truncated, "truncated");
  std::vector<uint8_t> flipped = good;
  flipped[flipped.size() / 2] ^= 0x40;
  expect_error(flipped, "corrupted");
  expect_error(std::vector<uint8_t>(100, 7), "not a hilorl checkpoint");
  // The good checkpoint still loads and evaluates.
  write_file_atomic(ck, good.data(), good.size());
  const EvalReport now = Trainer::open_run(registry(), d, 2)->evaluate(5);
  EXPECT_EQ(now.episodes, 5u);
  // Runs written by older builds still open, with the same components: state format 1 (before
  // pretrain.keep_best: no kept-state fields after the metrics rows), 2 (no restart state) and 3
  // (no shortfall of the kept state).
  {
    const std::vector<uint8_t> payload = open_checkpoint(good, ck);
    sdk::Reader r(payload.data(), payload.size(), ck);
    r.get<uint32_t>(), r.get<uint32_t>();
    size_t at = 8;
    for (int i = 0; i < 2; ++i) at += 8 + r.get_string().size();  // config, stage
    r.get<uint32_t>(), r.get<uint32_t>(), at += 8;                 // epoch, skill
    for (int i = 0; i < 4; ++i) r.get<uint64_t>(), at += 8;        // skill steps, env steps, episodes, rng
    const uint64_t rows = r.get<uint64_t>();
    at += 8;
    for (uint64_t i = 0; i < rows; ++i) at += 8 + r.get_string().size();
    r.get<double>(), r.get<uint32_t>();
    const size_t best = 8 + 4 + 8 + r.get_vector<uint8_t>().size();
    const size_t restart = 8 + r.get_vector<uint8_t>().size();
    const size_t shortfall = 8;
    std::vector<uint8_t> v1;
    for (uint32_t version : {1u, 2u, 3u}) {
      const size_t kept = version == 1 ? 0 : version == 2 ? best : best + restart;
      std::vector<uint8_t> old(payload.begin(), payload.begin() + at + kept);
      old[4] = static_cast<uint8_t>(version), old[5] = old[6] = old[7] = 0;
      old.insert(old.end(), payload.begin() + at + best + restart + shortfall, payload.end());
      const std::vector<uint8_t> file = seal_checkpoint(old);
      write_file_atomic(ck, file.data(), file.size());
      const EvalReport then = Trainer::open_run(registry(), d, 2)->evaluate(5);
      EXPECT_EQ(then.metrics.at("success").mean, now.metrics.at("success").mean) << "format " << version;
      EXPECT_EQ(then.ret.mean, now.ret.mean) << "format " << version;
      if (version == 1) v1 = old;
    }
    v1[4] = 5;  // a format from a newer build
    const std::vector<uint8_t> newer = seal_checkpoint(v1);
    write_file_atomic(ck, newer.data(), newer.size());
    try {
      Trainer::open_run(registry(), d, 2);
      ADD_FAILURE() << "no error for format 5";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("unsupported format version 5 (this build reads 1 to 4)"), std::string::npos) << e.what();
    }
  }
  fs::remove_all(d);
}

TEST(Loop, ARunWrittenBeforeKeysWereAddedOpensAndResumesWithTheirDefaults) {
  // A run whose config.json and checkpoint lack keys added since (here pretrain.restarts,
  // pretrain.restart_episodes and joint.select's bounds) reads them as their defaults: it opens,
  // evaluates as before, and resumes under today's resolved config.
  std::string d = tmpdir("older");
  const std::vector<std::string> sets = {"joint.epochs=1", "planner_training.epochs=1"};
  Trainer(registry(), small(d, sets)).run();
  const EvalReport now = Trainer::open_run(registry(), d, 1)->evaluate(5);
  nlohmann::json old = nlohmann::json::parse(slurp(d + "/config.json"));
  old["pretrain"].erase("restarts");
  old["pretrain"].erase("restart_episodes");
  old["joint"]["select"].erase("at_most");
  old["joint"]["select"].erase("at_least");
  write_file_atomic(d + "/config.json", old.dump(2) + "\n");
  const std::string ck = d + "/checkpoint.bin";
  const std::vector<uint8_t> payload = open_checkpoint(read_file(ck), ck);
  sdk::Reader r(payload.data(), payload.size(), ck);
  r.get<uint32_t>(), r.get<uint32_t>();
  const size_t after = 8 + 8 + r.get_string().size();
  sdk::Writer w;
  w.bytes.assign(payload.begin(), payload.begin() + 8);
  w.put_string(old.dump());
  w.bytes.insert(w.bytes.end(), payload.begin() + after, payload.end());
  const std::vector<uint8_t> file = seal_checkpoint(w.bytes);
  write_file_atomic(ck, file.data(), file.size());
  const EvalReport then = Trainer::open_run(registry(), d, 1)->evaluate(5);
  EXPECT_EQ(then.ret.mean, now.ret.mean);
  EXPECT_EQ(then.metrics.at("success").mean, now.metrics.at("success").mean);
  TrainOptions o = small(d, sets);
  o.resume = true;
  EXPECT_EQ(Trainer(registry(), o).run().ret.mean, Trainer::open_run(registry(), d, 1)->evaluate(10).ret.mean);
  fs::remove_all(d);
}

TEST(Loop, ChangingAComponentDropsTheConfigOfTheOneItReplaces) {
  // The highway preset configures planner.dlm; planner.mlp would reject its keys.
  json c = resolve_run_config("env.highway", "", {"planner.id=planner.mlp"});
  EXPECT_EQ(c["planner"]["config"], json::object());
  c = resolve_run_config("env.highway", R"({"planner": {"id": "planner.mlp", "config": {"hidden": [8]}}})", {});
  EXPECT_EQ(c["planner"]["config"], json::parse(R"({"hidden": [8]})"));
  c = resolve_run_config("env.highway", "", {"planner.id=planner.dlm"});  // the same id keeps it
  EXPECT_EQ(c["planner"]["config"]["depth"], 7);
}

TEST(Loop, FineTuningConfigIsTheSourceRunsChangedAndMayLackNewerKeys) {
  json base = resolve_run_config("env.highway", "", {"seed=3"});
  base["joint"].erase("train_planner");  // written before the key existed
  json c = resolve_run_config_over(base, R"({"joint": {"train_planner": false}})", {"env.config.lanes_count=3"});
  EXPECT_EQ(c["seed"], 3);
  EXPECT_EQ(c["joint"]["train_planner"], false);
  EXPECT_EQ(c["env"]["config"]["lanes_count"], 3);
  EXPECT_EQ(c["planner"]["config"]["depth"], 7);
  EXPECT_THROW(resolve_run_config_over(base, "", {"env.id=env.waypoints"}), Error);
  EXPECT_THROW(resolve_run_config_over(base, "", {"joint.train_planer=false"}), Error);
}

TEST(Loop, ConfigErrorsNameTheKey) {
  try {
    resolve_run_config("env.waypoints", "", {"ppo.clipp=0.1"});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ppo.clipp"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("did you mean 'clip'?"), std::string::npos) << e.what();
  }
  EXPECT_THROW(resolve_run_config("env.waypoints", "{not json", {}), Error);
  // A value of the wrong kind is named with what was expected.
  const std::pair<const char*, const char*> kinds[] = {{"pretrain.keep_best=maybe", "expected a boolean, got \"maybe\""},
                                                       {"pretrain.steps=1.5", "expected a whole number, got 1.5"},
                                                       {"eval.episodes=-3", "expected a whole number >= 0, got -3"},
                                                       {"ppo=0.1", "expected an object, got 0.1"},
                                                       {"ppo.critic_hidden=64", "expected a list, got 64"}};
  for (const auto& [set, message] : kinds) {
    try {
      resolve_run_config("env.waypoints", "", {set});
      ADD_FAILURE() << set;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(std::string(set).substr(0, std::string(set).find('='))), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(resolve_run_config("env.waypoints", R"({"ppo": {"lr": 1}, "policy": {"config": {"anything": "x"}}})", {}));
  // Component configs are the component's business: its own validation names the key.
  TrainOptions o = small(tmpdir("badkey"), {"policy.config.actor_lrr=0.1"});
  try {
    Trainer t(registry(), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("actor_lrr"), std::string::npos) << e.what();
  }
}

TEST(Loop, HiLoRLStarAndFlatBaselineRun) {
  std::string a = tmpdir("star"), b = tmpdir("flat");
  TrainOptions star = small(a);
  star.no_joint = true;
  Trainer(registry(), star).run();
  EXPECT_EQ(slurp(a + "/metrics.csv").find("\njoint,"), std::string::npos);
  TrainOptions flat = small(b, {"flat.steps=1000", "flat.eval_every=500"});
  flat.flat = true;
  EvalReport r = Trainer(registry(), flat).run();
  EXPECT_EQ(r.option_share.at("flat"), 1.0);
  EXPECT_NEAR(r.terminated_in.at("flat"), r.metrics.at("success").mean, 1e-12);
  EXPECT_NE(slurp(b + "/metrics.csv").find("\nflat,"), std::string::npos);
  fs::remove_all(a);
  fs::remove_all(b);
}

// Fine-tuning (the paper's section 4.5): start from a trained run under a changed environment,
// with the planner frozen: only the options learn.
TEST(Loop, FineTuneFromARunWithTheDecisionsFrozen) {
  std::string a = tmpdir("ft_src"), b = tmpdir("ft_dst");
  Trainer(registry(), small(a)).run();
  TrainOptions o = small(b, {"joint.train_planner=false", "joint.epochs=2", "env.config.radius=0.12"});
  o.from_run = a;
  Trainer(registry(), o).run();
  EXPECT_TRUE(fs::exists(b + "/eval_before.json"));
  EXPECT_TRUE(fs::exists(b + "/eval.json"));
  const std::string csv = slurp(b + "/metrics.csv");
  EXPECT_EQ(csv.find("\nplanner,"), std::string::npos);
  EXPECT_EQ(csv.find("\npretrain"), std::string::npos);
  EXPECT_NE(csv.find("\njoint,2,"), std::string::npos);
  auto src = Trainer::open_run(registry(), a, 1), dst = Trainer::open_run(registry(), b, 1);
  EXPECT_EQ(src->hierarchy().master().planner->save(), dst->hierarchy().master().planner->save()) << "the planner was not frozen";
  EXPECT_NE(src->hierarchy().master().options[0]->save(0), dst->hierarchy().master().options[0]->save(0)) << "the options did not learn";
  // Not from an unfinished run, and not into a flat run.
  const std::string c = tmpdir("ft_bad");
  TrainOptions bad = small(c);
  bad.from_run = tmpdir("ft_missing");
  EXPECT_THROW(Trainer(registry(), bad), Error);
  for (const auto& d : {a, b, c, bad.from_run}) fs::remove_all(d);
}

// pretrain.fine_tune: the transferred options pre-train again on the changed environment (their
// skills' targets, from their trained state) before the joint stage; the planner stays frozen.
// Interrupted inside that stage, the fine-tune resumes to the same numbers.
TEST(Loop, FineTuneCanPreTrainTheTransferredOptionsAgainFirst) {
  const std::string a = tmpdir("ftp_src"), b = tmpdir("ftp_dst"), c = tmpdir("ftp_resumed");
  Trainer(registry(), small(a)).run();
  const std::vector<std::string> sets = {"joint.train_planner=false", "joint.epochs=2", "env.config.radius=0.12",
                                         "pretrain.fine_tune=true", "pretrain.steps=1000", "pretrain.eval_every=500"};
  TrainOptions o = small(b, sets);
  o.from_run = a;
  Trainer(registry(), o).run();
  const std::string csv = slurp(b + "/metrics.csv");
  EXPECT_EQ(csv.find("\npretrain/"), std::string::npos);
  for (const char* skill : {"go_to_a", "go_to_b"}) EXPECT_NE(csv.find(std::string("\nrefresher/") + skill + ",1,"), std::string::npos) << skill;
  EXPECT_LT(csv.find("\nrefresher/"), csv.find("\njoint,1,"));
  EXPECT_TRUE(fs::exists(b + "/eval_before.json"));
  auto src = Trainer::open_run(registry(), a, 1), dst = Trainer::open_run(registry(), b, 1);
  EXPECT_EQ(src->hierarchy().master().planner->save(), dst->hierarchy().master().planner->save()) << "the planner was not frozen";
  // Stopped in the second skill's pre-training, then resumed: the same run.
  std::atomic<bool> stop{false};
  TrainOptions first = small(c, sets);
  first.from_run = a;
  first.interrupt = &stop;
  first.progress = [&](const Progress& p) {
    if (p.stage == "refresher/go_to_b") stop = true;
  };
  EXPECT_THROW(Trainer(registry(), first).run(), Interrupted);
  TrainOptions rest = small(c, sets);
  rest.resume = true;
  Trainer(registry(), rest).run();
  EXPECT_EQ(slurp(c + "/metrics.csv"), csv);
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

// A pool holds the options with their replay buffers, so loading it continues exactly as the
// run that pre-trained them: the same evaluation, with and without joint.reset_replay.
TEST(Loop, APoolRunIsTheSameRunAsPreTrainingInProcess) {
  for (const char* reset : {"joint.reset_replay=false", "joint.reset_replay=true"}) {
    std::string a = tmpdir("pool_full"), p = tmpdir("pool_only"), b = tmpdir("pool_used");
    EvalReport full = Trainer(registry(), small(a, {reset})).run();
    TrainOptions pre = small(p, {reset});
    pre.pretrain_only = true;
    Trainer(registry(), pre).run();
    TrainOptions use = small(b, {reset});
    use.pool_dir = p + "/pretrained";
    EvalReport pooled = Trainer(registry(), use).run();
    EXPECT_EQ(full.ret.mean, pooled.ret.mean) << reset;
    EXPECT_EQ(full.metrics.at("success").mean, pooled.metrics.at("success").mean) << reset;
    EXPECT_EQ(full.length.mean, pooled.length.mean) << reset;
    for (const auto& d : {a, p, b}) fs::remove_all(d);
  }
}

// Initiation sets (env.h skill_available): the planner chooses among the options that may start.
// In waypoints with "initiation", go_to_a may start only before A and go_to_b only after it, so
// every decision is forced: each volley's option is available, its log-probability is 0, and the
// pipeline (PPO on those decisions, joint training) still solves the task.
TEST(Loop, DecisionsAreTakenAmongTheAvailableOptions) {
  TrainOptions o;
  o.config = resolve_run_config("env.waypoints", "", {"seed=0", "env.config.initiation=true"});
  o.out_dir = tmpdir("initiation");
  Trainer t(registry(), o);
  EvalReport r = t.run();
  EXPECT_GE(r.metrics.at("success").mean, 0.95);
  Hierarchy& h = t.hierarchy();
  ASSERT_TRUE(h.master().env->has_initiation());
  const VolleyParams p = VolleyParams::from(o.config);
  uint32_t before_a = 0, after_a = 0;
  for (VolleyMode mode : {VolleyMode::collect, VolleyMode::evaluate}) {
    for (const Episode& ep : run_volley_episodes(h, 500, 20, mode, p)) {
      ASSERT_FALSE(ep.volleys.empty());
      EXPECT_EQ(ep.volleys.front().available, (std::vector<uint32_t>{1, 0}));  // A not yet visited
      for (const Volley& v : ep.volleys) {
        ASSERT_EQ(v.available.size(), 2u);
        EXPECT_EQ(v.available[v.option], 1u);
        EXPECT_EQ(v.available[0] + v.available[1], 1u);
        EXPECT_EQ(v.logp, 0.0);  // the only available option has probability 1
        (v.available[0] ? before_a : after_a) += 1;
      }
    }
  }
  EXPECT_GT(before_a, 0u);
  EXPECT_GT(after_a, 0u);
  // A controller that always asks for go_to_b gets it only once A is visited.
  VolleyHooks always_b;
  always_b.decide = [](const double*, const uint32_t*, uint32_t) { return 1u; };
  for (const Episode& ep : run_volley_episodes(h, 900, 10, VolleyMode::evaluate, p, &always_b)) {
    EXPECT_EQ(ep.volleys.front().option, 0u);
    for (const Volley& v : ep.volleys) EXPECT_EQ(v.option, v.available[1] ? 1u : 0u);
  }
  fs::remove_all(o.out_dir);
}

// The ratio of PPO's first minibatch compares the collection-time parameters with themselves
// under one noise draw: exactly 1, so nothing is clipped before the policy has moved. The ratio
// against the log-probability stored at collection (another draw of the DLM's Gumbel noise and
// dropout) is not 1 even then.
TEST(Loop, PpoRatioIsOneBeforeTheFirstUpdate) {
  for (const char* ratio : {"common_noise", "collected"}) {
    json cfg = resolve_run_config("env.waypoints", "", {"seed=3", std::string("ppo.ratio=") + ratio});
    Hierarchy h(registry(), cfg, 1);
    const std::vector<Episode> eps = run_volley_episodes(h, 40, 16, VolleyMode::collect, VolleyParams::from(cfg));
    PpoParams p = PpoParams::from(cfg["ppo"]);
    p.epochs = 1;
    p.minibatch = 100000;  // one minibatch: the statistics are those of the first update
    Rng rng(7);
    const PpoStats s = ppo_update(h, eps, p, rng);
    ASSERT_GT(s.samples, 20u);
    if (std::string(ratio) == "common_noise") {
      EXPECT_EQ(s.approx_kl, 0.0);
      EXPECT_EQ(s.clip_fraction, 0.0);
    } else {
      EXPECT_GT(std::abs(s.approx_kl), 1e-6) << "the stored log-probabilities were drawn under other noise";
    }
  }
  EXPECT_THROW(resolve_run_config("env.waypoints", "", {"ppo.ratio=fresh"}), Error);  // before any work
}

// An option's termination: with volley_ends_at_done the planner decides again in the step after
// the option's skill reports done, so no volley runs on past its option's done.
TEST(Loop, AVolleyEndsWhenItsOptionIsDone) {
  TrainOptions o = small(tmpdir("ends_at_done"), {"volley=12", "volley_ends_at_done=true"});
  Trainer t(registry(), o);
  t.run();
  Hierarchy& h = t.hierarchy();
  uint32_t short_volleys = 0;
  for (const Episode& ep : run_volley_episodes(h, 300, 20, VolleyMode::evaluate, VolleyParams::from(o.config))) {
    for (size_t k = 0; k + 1 < ep.volleys.size(); ++k) {
      const Volley& v = ep.volleys[k];
      EXPECT_LE(v.steps, 12u);
      short_volleys += v.steps < 12;
    }
  }
  EXPECT_GT(short_volleys, 0u) << "no option reported done inside a 12-step volley";
  fs::remove_all(o.out_dir);
}

// An experiment's file applies to the environment --env names: the Fetch experiments run on ODE
// with the same task, reward and budgets as on Bullet.
TEST(Loop, AConfigFilesEnvironmentConfigFollowsTheEnvironmentChosen) {
  const std::string file = R"({"env": {"id": "env.fetch_bullet", "config": {"task": "pick_lift_place"}}})";
  json bullet = resolve_run_config("", file, {}), ode = resolve_run_config("env.fetch_ode", file, {});
  EXPECT_EQ(ode["env"]["id"], "env.fetch_ode");
  EXPECT_EQ(ode["env"]["config"]["task"], "pick_lift_place");
  ode["env"]["id"] = bullet["env"]["id"];
  EXPECT_EQ(ode, bullet);
  json set = resolve_run_config("", file, {"env.id=env.fetch_ode"});
  EXPECT_EQ(set["env"]["config"], bullet["env"]["config"]);
}

// The flat baseline needs no skills: env.pendulum has none.
TEST(Loop, FlatBaselineRunsOnAnEnvironmentWithoutSkills) {
  TrainOptions o;
  o.config = resolve_run_config("env.pendulum", "", {"flat.steps=400", "flat.eval_every=200", "eval.episodes=2"});
  o.out_dir = tmpdir("flat_pendulum");
  o.flat = true;
  EvalReport r = Trainer(registry(), o).run();
  EXPECT_EQ(r.episodes, 2u);
  EXPECT_EQ(r.option_share.at("flat"), 1.0);
  EXPECT_EQ(Trainer::open_run(registry(), o.out_dir, 1)->evaluate(2).ret.mean, r.ret.mean);
  TrainOptions h = o;
  h.flat = false;
  h.out_dir = tmpdir("hier_pendulum");
  try {
    Trainer(registry(), h);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has no skills"), std::string::npos) << e.what();
  }
  fs::remove_all(o.out_dir);
  fs::remove_all(h.out_dir);
}

// The automaton round trip on highway with a small budget, as `hilorl run` / `hilorl automaton`
// write it and `hilorl eval --automaton` reads it: synthesise and replay, write the files, load
// automaton.json and replay it on the replay's episodes: the same numbers.
TEST(Loop, HighwayAutomatonFileReplaysAsSynthesised) {
  TrainOptions o;
  o.config = resolve_run_config("env.highway", "",
                                {"seed=2", "pretrain.steps=600", "pretrain.eval_every=300", "pretrain.restarts=1",
                                 "planner_training.epochs=2", "planner_training.episodes=4", "joint.epochs=1",
                                 "joint.episodes=2", "joint.select.restarts=1", "joint.select.episodes=0",
                                 "eval.episodes=10", "automaton.replay_episodes=20"});
  o.out_dir = tmpdir("highway-automaton");
  Trainer t(registry(), o);
  t.run();
  Hierarchy& h = t.hierarchy();
  const AutomatonSummary sum = synthesise_and_write(h, o.config, 40, 20, o.out_dir + "/automaton");
  EXPECT_EQ(sum.replay.episodes, 20u);
  EXPECT_GT(sum.replay.decisions, 0u);
  EXPECT_EQ(sum.replay.planner.episodes, 20u);
  const Automaton a = load_automaton_file(h, o.out_dir + "/automaton/automaton.json");
  const ReplayResult again = replay(h, a, o.config["automaton"]["replay_episodes"], VolleyParams::from(o.config), replay_seed(o.config));
  EXPECT_EQ(again.to_json(), sum.replay.to_json());
  nlohmann::json written = nlohmann::json::parse(slurp(o.out_dir + "/automaton/replay.json"));
  EXPECT_EQ(written, sum.replay.to_json());
  // Edited as a person would: drop every merge rule and default to accelerate: no lane changes.
  nlohmann::json edited = nlohmann::json::parse(slurp(o.out_dir + "/automaton/automaton.json"));
  for (auto& st : edited["states"]) {
    auto& dl = st["decision_list"];
    nlohmann::json kept = nlohmann::json::array();
    for (const auto& r : dl["rules"])
      if (r["option"].get<std::string>().rfind("merge_", 0) != 0) kept.push_back(r);
    dl["rules"] = kept;
    dl["default"] = {{"option", "accelerate"}};
  }
  const ReplayResult straight = replay(h, load_automaton(h, edited, "edited"), 20, VolleyParams::from(o.config), replay_seed(o.config));
  EXPECT_EQ(straight.undecided, 0u);
  EXPECT_EQ(straight.controller.option_share.at("merge_left"), 0.0);
  EXPECT_EQ(straight.controller.option_share.at("merge_right"), 0.0);
  EXPECT_GT(straight.controller.option_share.at("accelerate"), 0.0);
  fs::remove_all(o.out_dir);
}

// `options` gives a skill its own policy: the config merges over policy.config for the same id
// and replaces it for another; a name that is no skill is an error that lists the skills.
TEST(Loop, OptionsGiveSkillsTheirOwnPolicy) {
  const nlohmann::json cfg = resolve_run_config(
      "env.waypoints", R"({"options": {"b": {"config": {"gamma": 0.5}}, "c": {"id": "policy.other", "config": {"k": 1}}}})", {});
  const std::vector<std::string> skills = {"a", "b", "c"};
  const OptionPolicy a = option_policy(cfg, skills, 0), b = option_policy(cfg, skills, 1), c = option_policy(cfg, skills, 2);
  EXPECT_EQ(a.id, cfg["policy"]["id"]);
  EXPECT_EQ(a.config, cfg["policy"]["config"]);
  nlohmann::json want = cfg["policy"]["config"];
  want["gamma"] = 0.5;
  EXPECT_EQ(b.id, cfg["policy"]["id"]);
  EXPECT_EQ(b.config, want) << "merged over policy.config";
  EXPECT_EQ(c.id, "policy.other");
  EXPECT_EQ(c.config, nlohmann::json({{"k", 1}})) << "another component: policy.config does not apply";

  Hierarchy h(registry(), resolve_run_config("env.waypoints", "", {}), 1);
  const nlohmann::json bad = resolve_run_config("env.waypoints", R"({"options": {"nowhere": {}}})", {});
  try {
    Hierarchy x(registry(), bad, 1);
    FAIL() << "an unknown skill name was accepted";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("options.nowhere"), std::string::npos) << msg;
    EXPECT_NE(msg.find(h.option_names()[0]), std::string::npos) << msg;
  }
  const nlohmann::json wrong = resolve_run_config("env.waypoints", R"({"options": {"a": {"policy": "x"}}})", {});
  EXPECT_THROW(option_policy(wrong, skills, 0), Error);
}

// Synthesis on env.waypoints (reach A, then B): the minimised automaton of a trained run is
// isomorphic to the known task automaton q0 --go_to_a--> q1 --go_to_b--> (q2), and replaying it
// as the controller agrees with the planner and solves the task; its file loads back as the same
// controller, edited files drive as written, and malformed ones are errors that say where.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <unistd.h>

#include "hilorl/core/automaton.hpp"
#include "hilorl/core/error.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/trainer.hpp"

using namespace hilorl;
namespace fs = std::filesystem;

namespace {

// Train on waypoints (with the extra --set values), synthesise from 300 traces and check that
// the minimised automaton is the task automaton and replays as a controller; `more` then looks
// at the result.
void check_task_automaton(const std::vector<std::string>& sets,
                          const std::function<void(const Hierarchy&, const SynthesisResult&)>& more = {}) {
  Registry reg;
  reg.load_search_path();
  TrainOptions o;
  std::vector<std::string> all = {"seed=0", "eval.episodes=20"};
  all.insert(all.end(), sets.begin(), sets.end());
  o.config = resolve_run_config("env.waypoints", "", all);
  o.out_dir = (fs::temp_directory_path() / ("hilorl-synth-" + std::to_string(::getpid()))).string();
  fs::remove_all(o.out_dir);
  Trainer t(reg, o);
  t.run();
  Hierarchy& h = t.hierarchy();
  SynthesisParams p = synthesis_params(o.config, 300);
  p.seed = 777;
  SynthesisResult s = synthesise(h, p);
  EXPECT_GE(s.successes, 270u);

  // The known automaton over the options (go_to_a = 0, go_to_b = 1).
  Dfa known;
  known.states = 3;
  known.symbols = 2;
  known.initial = 0;
  known.accepting = {0, 0, 1};
  known.delta = {1, Dfa::kNone, Dfa::kNone, 2, Dfa::kNone, Dfa::kNone};
  Dfa got = canonical(s.minimised.dfa());
  EXPECT_EQ(got.states, known.states);
  EXPECT_EQ(got.delta, known.delta);
  EXPECT_EQ(got.accepting, known.accepting);
  ASSERT_EQ(s.minimised.options, (std::vector<std::string>{"go_to_a", "go_to_b"}));
  // The states read as the task: before A, after A, accomplished.
  ASSERT_EQ(s.minimised.states.size(), 3u);
  nlohmann::json j = automaton_json(h, s.minimised, s);
  EXPECT_EQ(j["states"][2]["accepting"], true);
  EXPECT_FALSE(j["states"][0]["conditions"].empty());
  // The unminimised automaton is never smaller.
  EXPECT_GE(s.unminimised.states.size(), s.minimised.states.size());

  // The decision lists reproduce the planner on the traces, and on held-out episodes.
  EXPECT_EQ(s.undecided, 0u);
  EXPECT_GE(s.fit, 0.99);
  ReplayResult r = replay(h, s.minimised, 200, VolleyParams::from(o.config), 999);
  EXPECT_EQ(r.episodes, 200u);
  EXPECT_GE(r.agreement, 0.99);
  EXPECT_EQ(r.undecided, 0u);
  EXPECT_GE(r.success, 0.9);
  // The task metrics under the automaton's control fall in the planner's interval.
  const MetricStat &as = r.controller.metrics.at("success"), &ps = r.planner.metrics.at("success");
  EXPECT_EQ(r.planner.episodes, 200u);
  EXPECT_GE(as.mean, ps.low);
  EXPECT_LE(as.mean, ps.high);

  auto files = write_automaton_files(h, s, &r, o.out_dir + "/automaton");
  EXPECT_TRUE(fs::exists(o.out_dir + "/automaton/automaton.dot"));
  EXPECT_TRUE(fs::exists(o.out_dir + "/automaton/automaton_unminimised.json"));
  if (more) more(h, s);
  fs::remove_all(o.out_dir);
}

}  // namespace

TEST(Synthesis, WaypointsAutomatonIsTheTaskAutomaton) { check_task_automaton({}); }

// With initiation sets the decisions are taken among the options that may start, and the
// automaton's conditions say which could not: before A go_to_b may not start, after A go_to_a.
TEST(Synthesis, InitiationSetsEnterTheConditions) {
  check_task_automaton({"env.config.initiation=true"}, [](const Hierarchy& h, const SynthesisResult& s) {
    const Automaton& a = s.minimised;
    const uint32_t q0 = a.initial;
    const int32_t q1 = a.transitions[q0][0].first;
    ASSERT_GE(q1, 0);
    for (const auto& [c, n] : a.states[q0].conditions) EXPECT_EQ(c.unavailable, (std::vector<uint32_t>{1}));
    for (const auto& [c, n] : a.states[q1].conditions) EXPECT_EQ(c.unavailable, (std::vector<uint32_t>{0}));
    const nlohmann::json j = automaton_json(h, a, s);
    EXPECT_NE(j["states"][q0]["conditions"][0]["text"].get<std::string>().find("NOT go_to_b may start"), std::string::npos);
    EXPECT_NE(automaton_dot(j, "test").find("NOT go_to_b"), std::string::npos);
  });
}

namespace {

// One trained waypoints run shared by the file tests below, with its synthesised automaton.
struct WaypointsRun {
  Registry reg;
  std::unique_ptr<Trainer> trainer;
  SynthesisResult synthesis;
  std::string dir;
  WaypointsRun() {
    reg.load_search_path();
    TrainOptions o;
    o.config = resolve_run_config("env.waypoints", "", {"seed=0", "eval.episodes=20"});
    dir = (fs::temp_directory_path() / ("hilorl-file-" + std::to_string(::getpid()))).string();
    fs::remove_all(dir);
    o.out_dir = dir;
    trainer = std::make_unique<Trainer>(reg, o);
    trainer->run();
    synthesis = synthesise(trainer->hierarchy(), synthesis_params(o.config, 300));
  }
  ~WaypointsRun() { fs::remove_all(dir); }
  Hierarchy& h() { return trainer->hierarchy(); }
  const nlohmann::json& config() { return trainer->config(); }
  ReplayResult replay_of(const Automaton& a, uint32_t episodes) {
    return replay(h(), a, episodes, VolleyParams::from(config()), replay_seed(config()));
  }
};

WaypointsRun& run() {
  static WaypointsRun r;
  return r;
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = run().dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// The synthesised file with `edit` applied must fail to load with a message containing every
// one of `says`.
void expect_error(const std::function<void(nlohmann::json&)>& edit, const std::vector<std::string>& says) {
  nlohmann::json j = automaton_json(run().h(), run().synthesis.minimised, run().synthesis);
  edit(j);
  try {
    load_automaton(run().h(), j, "edited.json");
    ADD_FAILURE() << "loaded: " << j.dump();
  } catch (const Error& e) {
    for (const auto& s : says) EXPECT_NE(std::string(e.what()).find(s), std::string::npos) << e.what() << "\nlacks: " << s;
  }
}

const std::string kExamples = HILORL_EXAMPLES_DIR "/edited_automaton/";

}  // namespace

// Synthesise -> write the files -> load automaton.json -> replay: the same numbers, decision for
// decision, as replaying the synthesised automaton.
TEST(AutomatonFile, TheWrittenFileIsTheSameController) {
  WaypointsRun& w = run();
  const ReplayResult direct = w.replay_of(w.synthesis.minimised, 100);
  write_automaton_files(w.h(), w.synthesis, &direct, w.dir + "/automaton");
  const Automaton loaded = load_automaton_file(w.h(), w.dir + "/automaton/automaton.json");
  const ReplayResult again = w.replay_of(loaded, 100);
  EXPECT_EQ(again.to_json(), direct.to_json());
  EXPECT_GE(direct.agreement, 0.99);
  // The file holds each state's list in words and as a formula, with its synthesis counts.
  const nlohmann::json j = automaton_json(w.h(), w.synthesis.minimised, w.synthesis);
  for (const auto& s : j["states"]) {
    ASSERT_TRUE(s["decision_list"].contains("default")) << s.dump();
    for (const auto& r : s["decision_list"]["rules"]) {
      EXPECT_TRUE(r.contains("text") && r.contains("formula") && r.contains("decisions")) << r.dump();
    }
  }
  // The unminimised automaton's file is a controller too.
  EXPECT_NO_THROW(load_automaton_file(w.h(), w.dir + "/automaton/automaton_unminimised.json"));
}

// Hand-written files (examples/edited_automaton): the task automaton drives as the planner does;
// the same with "after A: go_to_a" never reaches B; one state with one rule solves the task.
TEST(AutomatonFile, EditedFilesDriveAsWritten) {
  WaypointsRun& w = run();
  const ReplayResult task = w.replay_of(load_automaton_file(w.h(), kExamples + "waypoints_task.json"), 100);
  EXPECT_GE(task.success, 0.9);
  EXPECT_GE(task.agreement, 0.99);
  const ReplayResult never_b = w.replay_of(load_automaton_file(w.h(), kExamples + "waypoints_never_b.json"), 100);
  EXPECT_EQ(never_b.success, 0.0);
  EXPECT_EQ(never_b.controller.option_share.at("go_to_b"), 0.0);
  EXPECT_LT(never_b.agreement, 0.9);  // the planner would have gone to B
  const ReplayResult one = w.replay_of(load_automaton_file(w.h(), kExamples + "waypoints_one_rule.json"), 100);
  EXPECT_GE(one.success, 0.9);
  EXPECT_GE(one.agreement, 0.99);
  EXPECT_EQ(one.by_rule.size(), 1u);
  EXPECT_GT(one.by_rule[0][0].first, 0u);  // the rule decided (go_to_b after A)
  EXPECT_GT(one.by_rule[0][1].first, 0u);  // and the default (go_to_a before)
}

TEST(AutomatonFile, MalformedFilesAreErrorsThatSayWhere) {
  WaypointsRun& w = run();
  const auto rule = [](const std::string& option, const nlohmann::json& guard) {
    return nlohmann::json{{"option", option}, {"if", guard}};
  };
  expect_error([](auto& j) { j["states"][0]["decision_list"]["rules"].push_back(
                   {{"option", "go_to_b"}, {"if", {{{"id", "no_such_predicate"}, {"value", true}}}}}); },
               {"edited.json", "state q0, rule 1, literal 1", "unknown predicate id 'no_such_predicate'"});
  expect_error([&](auto& j) { j["states"][1]["decision_list"]["rules"].push_back(rule("fly", nlohmann::json::array())); },
               {"state q1, rule 1", "unknown option 'fly'", "go_to_a, go_to_b"});
  expect_error([](auto& j) { j["states"][2]["decision_list"].erase("default"); }, {"state q2, decision_list", "no 'default'"});
  expect_error([](auto& j) { j["states"][1].erase("decision_list"); }, {"state q1", "'decision_list' is missing"});
  expect_error([](auto& j) { j["transitions"].push_back({{"from", 0}, {"option", "go_to_a"}, {"to", 2}}); },
               {"transitions[2]", "non-deterministic", "state q0 already leaves on go_to_a (to q1)"});
  expect_error([](auto& j) { j["transitions"].push_back({{"from", 0}, {"option", "go_to_b"}, {"to", 7}}); },
               {"transitions[2], 'to'", "no state q7"});
  // A rule that an earlier rule always pre-empts, and a default no input can reach.
  const nlohmann::json visited = {{{"id", "visited_a"}, {"value", true}}};
  nlohmann::json both = visited;
  both.push_back({{"option", "go_to_a"}, {"available", true}});
  expect_error([&](auto& j) {
    auto& rules = j["states"][0]["decision_list"]["rules"];
    rules.push_back(rule("go_to_b", visited));
    rules.push_back(rule("go_to_b", both));
  }, {"state q0, rule 2", "can never decide", "rule 1 (go_to_b IF visited_a == 1)"});
  expect_error([&](auto& j) {
    auto& dl = j["states"][0]["decision_list"];
    dl["rules"].push_back(rule("go_to_a", visited));
    dl["rules"].push_back(rule("go_to_b", both));
  }, {"state q0, rule 2", "can never decide", "rule 1 (go_to_a IF visited_a == 1)"});
  expect_error([&](auto& j) {
    auto& dl = j["states"][0]["decision_list"];
    dl["rules"].push_back(rule(dl["default"]["option"], nlohmann::json::array()));
  }, {"state q0, decision_list, default", "can never decide", "IF TRUE"});
  expect_error([&](auto& j) {
    nlohmann::json g = visited;
    g.push_back({{"id", "visited_a"}, {"value", false}});
    j["states"][0]["decision_list"]["rules"].push_back(rule("go_to_b", g));
  }, {"state q0, rule 1", "can never hold"});
  expect_error([&](auto& j) {
    j["states"][0]["decision_list"]["rules"].push_back(rule("go_to_b", {{{"predicate", 0}, {"id", "visited_a"}, {"value", true}}}));
  }, {"state q0, rule 1, literal 1", "predicate 0 is", "not 'visited_a'"});
  expect_error([](auto& j) { j["options"] = {"go_to_b", "go_to_a"}; }, {"edited.json", "the run's options are [go_to_a, go_to_b]"});
  expect_error([](auto& j) { j["initial"] = 9; }, {"'initial'", "no state q9"});
  // Not JSON at all, and a file that is not there.
  try {
    load_automaton_file(w.h(), write("bad.json", "{\"options\": [\"go_to_a\", "));
    ADD_FAILURE() << "bad JSON loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: not valid JSON"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_automaton_file(w.h(), w.dir + "/absent.json"), Error);
}

// Episodes too short to reach B: no trace is accepted, Hopcroft leaves no state, and synthesis,
// replay and the files still come out (the replay has no controller to run: the planner only).
TEST(Synthesis, NoAcceptedTraceGivesAnEmptyAutomaton) {
  Registry reg;
  reg.load_search_path();
  TrainOptions o;
  o.config = resolve_run_config("env.waypoints", "",
                                {"seed=0", "env.config.max_steps=3", "pretrain.steps=300", "pretrain.eval_every=300",
                                 "planner_training.epochs=1", "planner_training.episodes=2", "joint.epochs=1",
                                 "joint.episodes=1", "eval.episodes=2"});
  o.out_dir = (fs::temp_directory_path() / ("hilorl-empty-" + std::to_string(::getpid()))).string();
  fs::remove_all(o.out_dir);
  Trainer t(reg, o);
  t.run();
  const AutomatonSummary sum = synthesise_and_write(t.hierarchy(), o.config, 20, 5, o.out_dir + "/automaton");
  EXPECT_EQ(sum.successes, 0u);
  EXPECT_EQ(sum.states, 0u);
  EXPECT_GT(sum.unminimised_states, 0u);
  EXPECT_EQ(sum.replay.decisions, 0u);
  EXPECT_EQ(sum.replay.planner.episodes, 5u);
  EXPECT_THROW(load_automaton_file(t.hierarchy(), o.out_dir + "/automaton/automaton.json"), Error);
  EXPECT_NO_THROW(load_automaton_file(t.hierarchy(), o.out_dir + "/automaton/automaton_unminimised.json"));
  fs::remove_all(o.out_dir);
}

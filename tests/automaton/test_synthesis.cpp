// Synthesis on env.waypoints (reach A, then B): the minimised automaton of a trained run is
// isomorphic to the known task automaton q0 --go_to_a--> q1 --go_to_b--> (q2), and replaying it
// as the controller agrees with the planner and solves the task.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include "hilorl/core/automaton.hpp"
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
  SynthesisResult s = synthesise(h, 300, o.config["volley"], 777);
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

  ReplayResult r = replay(h, s, 100, o.config["volley"], 999);
  EXPECT_GE(r.agreement, 0.9);
  EXPECT_GE(r.success, 0.9);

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
    const std::string dot = automaton_dot(h, a, "test");
    EXPECT_NE(dot.find("NOT go_to_b may start"), std::string::npos) << dot;
  });
}

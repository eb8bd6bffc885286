// Every experiment in docs/experiments resolves, the way docs/results.md runs it, to the
// environment, reward and budgets its rows report: a preset or a file that drifts from the
// table (or a command that drops part of its config) fails here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "hilorl/core/run_config.hpp"

using namespace hilorl;
using nlohmann::json;

namespace {

std::string experiment(const std::string& name) {
  std::ifstream f(std::string(HILORL_EXPERIMENTS_DIR) + "/" + name + ".json");
  EXPECT_TRUE(f) << name;
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct Row {
  const char* file;
  const char* env;     // --env, or "" for the file's own
  const char* env_id;  // what the run trains on
  const char* task;    // env.config.task ("" = not a Fetch row)
  const char* reward;  // env.config.reward ("" = the environment's own default)
  uint32_t planner_epochs, planner_episodes, joint_epochs, eval_episodes;
  bool initiation_sets = false;  // Fetch's env.config.initiation_sets
};

// The rows of docs/results.md (Tables 1-5 and the overtake automaton).
const Row kRows[] = {
    {"highway", "", "env.highway", "", "", 60, 32, 20, 500},
    {"highway_mlp", "", "env.highway", "", "", 60, 32, 20, 500},
    {"highway_rules", "", "env.highway", "", "", 0, 32, 20, 500},
    {"highway_overtake", "", "env.highway", "", "", 200, 32, 20, 500},
    {"fetch_pick_place", "", "env.fetch_bullet", "pick_place", "sparse", 200, 32, 20, 500},
    {"fetch_pick_place", "env.fetch_ode", "env.fetch_ode", "pick_place", "sparse", 200, 32, 20, 500},
    {"fetch_pick_place_corner", "", "env.fetch_bullet", "pick_place_corner", "sparse", 200, 32, 20, 500, true},
    {"fetch_pick_place_corner", "env.fetch_ode", "env.fetch_ode", "pick_place_corner", "sparse", 200, 32, 20, 500, true},
    {"fetch_pick_lift_place", "", "env.fetch_bullet", "pick_lift_place", "sparse", 200, 32, 20, 500, true},
    {"fetch_pick_lift_place", "env.fetch_ode", "env.fetch_ode", "pick_lift_place", "sparse", 200, 32, 20, 500, true},
    {"fetch_pick_place_progress", "", "env.fetch_bullet", "pick_place", "progress", 200, 32, 20, 500},
    {"fetch_pick_place_progress", "env.fetch_ode", "env.fetch_ode", "pick_place", "progress", 200, 32, 20, 500},
    {"fetch_pick_place_expert", "", "env.fetch_bullet", "pick_place", "sparse", 200, 32, 20, 500},
    {"fetch_pick_place_corner_expert", "", "env.fetch_bullet", "pick_place_corner", "sparse", 200, 32, 20, 500, true},
    {"fetch_pick_lift_place_expert", "", "env.fetch_bullet", "pick_lift_place", "sparse", 200, 32, 20, 500, true},
    // The planner over perfect options (the scripted controller's phases): the options' ceiling.
    {"fetch_pick_place_scripted_options", "", "env.fetch_bullet", "pick_place", "sparse", 200, 32, 20, 500},
    {"fetch_pick_place_scripted_options", "env.fetch_ode", "env.fetch_ode", "pick_place", "sparse", 200, 32, 20, 500},
    {"fetch_pick_place_corner_scripted_options", "", "env.fetch_bullet", "pick_place_corner", "sparse", 200, 32, 20, 500, true},
    {"fetch_pick_place_corner_scripted_options", "env.fetch_ode", "env.fetch_ode", "pick_place_corner", "sparse", 200, 32, 20, 500, true},
    {"fetch_pick_lift_place_scripted_options", "", "env.fetch_bullet", "pick_lift_place", "sparse", 200, 32, 20, 500, true},
    {"fetch_pick_lift_place_scripted_options", "env.fetch_ode", "env.fetch_ode", "pick_lift_place", "sparse", 200, 32, 20, 500, true},
};

}  // namespace

TEST(Experiments, EachResolvesToTheConfigItsRowReports) {
  for (const Row& r : kRows) {
    const std::string where = std::string(r.file) + (*r.env ? std::string(" --env ") + r.env : "");
    const json c = resolve_run_config(r.env, experiment(r.file), {});
    EXPECT_EQ(c["env"]["id"], r.env_id) << where;
    if (*r.task) {
      EXPECT_EQ(c["env"]["config"]["task"], r.task) << where;
    }
    if (*r.reward) {
      EXPECT_EQ(c["env"]["config"]["reward"], r.reward) << where;
      EXPECT_EQ(c["env"]["config"].value("initiation_sets", false), r.initiation_sets) << where;
    }
    EXPECT_EQ(c["planner_training"]["epochs"], r.planner_epochs) << where;
    EXPECT_EQ(c["planner_training"]["episodes"], r.planner_episodes) << where;
    EXPECT_EQ(c["joint"]["epochs"], r.joint_epochs) << where;
    EXPECT_EQ(c["eval"]["episodes"], r.eval_episodes) << where;
    if (std::string(r.file).find("_scripted_options") != std::string::npos) {
      // Each skill's option is the scripted controller's phase of that skill, nothing else.
      EXPECT_EQ(c["policy"]["id"], "policy.fetch_scripted") << where;
      EXPECT_EQ(c["policy"]["config"], json::object()) << where << ": the DDPG preset's config does not apply";
      ASSERT_EQ(c["options"].size(), 4u) << where;
      for (const char* skill : {"approach", "grab", "lift", "reach"})
        EXPECT_EQ(c["options"][skill], json({{"config", {{"phase", skill}}}})) << where << " " << skill;
    } else {
      EXPECT_EQ(c["options"], json::object()) << where;
    }
    if (*r.task && std::string(r.file).find("_scripted_options") == std::string::npos) {
      // The learned options pre-train also from their predecessors' hand-overs, along the chain
      // the task's planner uses: lift only where the task asks for it.
      json chain = {{"grab", {"approach"}}, {"reach", {"approach", "grab"}}};
      if (r.initiation_sets) chain["lift"] = {"approach", "grab"}, chain["reach"] = {"approach", "grab", "lift"};
      EXPECT_EQ(c["pretrain"]["handover"], chain) << where;
      EXPECT_EQ(c["pretrain"]["handover_share"], 0.5) << where;
      EXPECT_EQ(c["pretrain"]["confirm_episodes"], 200) << where;
    }
    if (std::string(r.file).find("_expert") != std::string::npos) {
      ASSERT_EQ(c["predicates"].size(), 2u) << where;
      EXPECT_EQ(c["predicates"][1]["id"], "predicates.fetch_expert") << where;
    }
  }
}

// A variant (the expert pack, the shaped reward) is its task's experiment but for what it varies,
// so that its row compares with the task's row.
TEST(Experiments, FetchVariantsDifferFromTheirTaskOnlyInWhatTheyVary) {
  for (const char* task : {"fetch_pick_place", "fetch_pick_place_corner", "fetch_pick_lift_place"}) {
    const json base = resolve_run_config("", experiment(task), {});
    json expert = resolve_run_config("", experiment(std::string(task) + "_expert"), {});
    ASSERT_EQ(expert["predicates"].size(), 2u) << task;
    expert["predicates"].erase(1);
    EXPECT_EQ(expert, base) << task << "_expert";
  }
  json shaped = resolve_run_config("", experiment("fetch_pick_place_progress"), {});
  shaped["env"]["config"]["reward"] = "sparse";
  EXPECT_EQ(shaped, resolve_run_config("", experiment("fetch_pick_place"), {}));
}

// One Fetch experiment on the two engines is the same run but for the engine.
TEST(Experiments, FetchRowsOnOdeDifferFromBulletOnlyInTheEngine) {
  for (const char* f : {"fetch_pick_place", "fetch_pick_place_corner", "fetch_pick_lift_place", "fetch_pick_place_progress",
                        "fetch_pick_place_scripted_options", "fetch_pick_place_corner_scripted_options",
                        "fetch_pick_lift_place_scripted_options"}) {
    json bullet = resolve_run_config("", experiment(f), {}), ode = resolve_run_config("env.fetch_ode", experiment(f), {});
    ode["env"]["id"] = bullet["env"]["id"];
    EXPECT_EQ(ode, bullet) << f;
  }
}

// Table 5 fine-tunes a pick_place run: the run's config with the smaller cube, the planner frozen,
// the options pre-trained again first (pretrain.fine_tune).
TEST(Experiments, TheSmallCubeFineTunesTheRunsConfig) {
  const json base = resolve_run_config("", experiment("fetch_pick_place"), {"seed=2"});
  const json c = resolve_run_config_over(base, experiment("fetch_small_cube"), {});
  EXPECT_EQ(c["env"]["config"]["cube_size"], 0.03);
  EXPECT_EQ(c["joint"]["train_planner"], false);
  EXPECT_EQ(c["joint"]["epochs"], 20);
  EXPECT_EQ(c["pretrain"]["fine_tune"], true);
  json rest = c, from = base;
  rest["env"]["config"].erase("cube_size"), from["env"]["config"].erase("cube_size");
  rest["joint"].erase("train_planner"), from["joint"].erase("train_planner");
  rest["pretrain"].erase("fine_tune"), from["pretrain"].erase("fine_tune");
  EXPECT_EQ(rest, from) << "only the cube, the frozen planner and the refresher change";
}

// The ceiling rows are the learned rows with perfect options: the same environment, planner and
// budgets; only the option policies and their (trivial) pre-training differ.
TEST(Experiments, TheScriptedOptionsRowsDifferFromTheLearnedOnlyInTheOptions) {
  for (const char* task : {"fetch_pick_place", "fetch_pick_place_corner", "fetch_pick_lift_place"}) {
    json learned = resolve_run_config("", experiment(task), {});
    json scripted = resolve_run_config("", experiment(std::string(task) + "_scripted_options"), {});
    for (json* c : {&learned, &scripted})
      for (const char* key : {"policy", "options", "pretrain"}) c->erase(key);
    EXPECT_EQ(scripted, learned) << task;
  }
}

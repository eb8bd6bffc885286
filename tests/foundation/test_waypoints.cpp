// env.waypoints through the ABI: the env contract the adapter enforces, determinism, skills,
// save / restore, and a scripted controller that solves the task.
#include <gtest/gtest.h>

#include <cmath>

#include "hilorl/core/components.hpp"

using namespace hilorl;

namespace {

struct Fixture : ::testing::Test {
  Registry reg;
  void SetUp() override { reg.load_file(std::string(PLUGIN_DIR) + "/hilorl_testenvs.so"); }
  std::unique_ptr<Environment> make(const std::string& cfg = "") {
    return std::make_unique<Environment>(reg.get("env.waypoints", HLR_KIND_ENV), cfg, reg.host());
  }
};

// Drive straight at the offset (dx, dy) stored at `off`.
void toward(const std::vector<double>& obs, int off, double* a) {
  double dx = obs[off], dy = obs[off + 1], n = std::hypot(dx, dy);
  a[0] = n > 0 ? dx / n : 0;
  a[1] = n > 0 ? dy / n : 0;
}

}  // namespace

TEST_F(Fixture, SpecNamesSkillsMetricsAndPredicates) {
  auto env = make();
  EXPECT_EQ(env->obs_dim(), 9u);
  EXPECT_EQ(env->act_dim(), 2u);
  EXPECT_EQ(env->skill_names(), (std::vector<std::string>{"go_to_a", "go_to_b"}));
  EXPECT_EQ(env->metric_names()[env->spec().success_metric], "success");
  ASSERT_NE(env->predicate_hint("predicates.interval"), nullptr);
  EXPECT_NE(env->predicate_hint("predicates.interval")->find("near_a"), std::string::npos);
  auto keyed = make(R"({"key": true})");
  EXPECT_EQ(keyed->obs_dim(), 13u);
  EXPECT_EQ(keyed->skill_names().front(), "go_to_k");
}

TEST_F(Fixture, StepBeforeResetAndNanActionsAreErrors) {
  auto env = make();
  std::vector<double> obs(env->obs_dim());
  double a[2] = {0, 0};
  try {
    env->step(a, obs.data());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("before reset"), std::string::npos) << e.what();
  }
  env->reset(1, obs.data());
  double nan_a[2] = {NAN, 0};
  try {
    env->step(nan_a, obs.data());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("action[0] (vx) is not finite"), std::string::npos) << e.what();
  }
}

TEST_F(Fixture, ActionsAreClippedAndEpisodesTruncate) {
  auto env = make(R"({"max_steps": 5})");
  std::vector<double> obs(env->obs_dim()), before(env->obs_dim());
  env->reset(3, obs.data());
  before = obs;
  double big[2] = {100, 0};
  env->step(big, obs.data());
  EXPECT_NEAR(obs[0] - before[0], std::min(0.1, 1.0 - before[0]), 1e-12);  // speed 0.1 * clip(100) = 0.1
  hlr_step_result r{};
  for (int i = 0; i < 4; ++i) r = env->step(big, obs.data());
  EXPECT_TRUE(r.truncated);
  EXPECT_THROW(env->step(big, obs.data()), Error);  // after the end
}

TEST_F(Fixture, SameSeedSameEpisodeDifferentSeedsDiffer) {
  auto a = make(), b = make();
  std::vector<double> oa(9), ob(9), oc(9);
  a->reset(42, oa.data());
  b->reset(42, ob.data());
  EXPECT_EQ(oa, ob);
  b->reset(43, oc.data());
  EXPECT_NE(oa, oc);
}

TEST_F(Fixture, ScriptedControllerSolvesBothVariants) {
  for (bool key : {false, true}) {
    auto env = make(key ? R"({"key": true})" : "");
    int n_success = 0;
    for (uint64_t seed = 0; seed < 20; ++seed) {
      std::vector<double> obs(env->obs_dim());
      env->reset(seed, obs.data());
      double total = 0;
      for (;;) {
        double a[2];
        int visited = key ? 11 : 8;
        int off = obs[visited] > 0.5 ? 5 : (key && obs[12] < 0.5 ? 8 : 2);
        toward(obs, off, a);
        auto r = env->step(a, obs.data());
        total += r.reward;
        if (r.terminated || r.truncated) break;
      }
      std::vector<double> m(env->spec().metric_count);
      env->metrics(m.data());
      n_success += m[0] > 0.5;
      if (m[0] > 0.5) {
        EXPECT_DOUBLE_EQ(total, 2.0);
      }
    }
    EXPECT_EQ(n_success, 20) << "key=" << key;
  }
}

TEST_F(Fixture, SkillsStartWhereTheyAreNeededAndReachTheirGoal) {
  auto env = make();
  std::vector<double> obs(env->obs_dim());
  for (uint32_t skill = 0; skill < 2; ++skill) {
    env->skill_reset(skill, 5, obs.data());
    EXPECT_EQ(obs[8], skill == 1 ? 1.0 : 0.0);  // go_to_b starts after A
    uint32_t done = 0;
    double shaped = 0;
    for (int t = 0; t < 60 && !done; ++t) {
      double a[2], r;
      toward(obs, skill == 0 ? 2 : 5, a);
      env->step(a, obs.data());
      env->skill_status(skill, &r, &done);
      shaped += r;
    }
    EXPECT_EQ(done, 1u) << "skill " << skill;
    EXPECT_GT(shaped, 0.0);
  }
}

TEST_F(Fixture, SaveRestoreContinuesIdentically) {
  auto env = make();
  std::vector<double> obs(9), o1(9), o2(9);
  env->reset(11, obs.data());
  double a[2] = {0.3, -0.2};
  env->step(a, obs.data());
  auto blob = env->save_state();
  env->step(a, o1.data());
  auto other = make();
  other->restore_state(blob);
  other->step(a, o2.data());
  EXPECT_EQ(o1, o2);
  EXPECT_EQ(other->save_state(), env->save_state());
  blob.resize(blob.size() / 2);
  EXPECT_THROW(other->restore_state(blob), Error);
}

TEST_F(Fixture, RenderIsSvg) {
  auto env = make();
  std::vector<double> obs(9);
  env->reset(1, obs.data());
  std::string svg = env->render_svg();
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
}

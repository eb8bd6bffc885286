// The Fetch environment on both engines, through the C ABI of the built plugins (loaded by the core).
#include "hilorl/cpp/rng.hpp"
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>

#include "plugin_host.hpp"

// Counts operator new calls (the plugins resolve it to this executable's definition).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
static std::atomic<uint64_t> g_news{0};
void* operator new(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using fetch_test::Env;
using fetch_test::Policy;

namespace {

using Rng = hilorl::sdk::Rng;

const hilorl::ComponentRecord& scripted() {
  return hilorl_test::component(HLR_FETCH_EXPERT_PLUGIN, "policy.fetch_scripted");
}

struct Engine {
  const char* name;
  const char* path;
  const char* id;
};

class FetchEnvTest : public ::testing::TestWithParam<Engine> {
 protected:
  const hilorl::ComponentRecord& engine() { return hilorl_test::component(GetParam().path, GetParam().id); }
  std::unique_ptr<Env> make(const std::string& config = "{}") { return std::make_unique<Env>(engine(), config); }
  // Runs the scripted controller for one episode; returns the success metric.
  double scripted_episode(Env& env, Policy& pol, uint64_t seed, double* min_grasp_gap = nullptr) {
    EXPECT_EQ(env.reset(seed), HLR_OK) << env.error();
    hlr_step_result r{};
    double a[4];
    for (uint32_t s = 0; s < env.spec().max_episode_steps; ++s) {
      pol.act(env.obs.data(), a);
      EXPECT_EQ(env.step(a, &r), HLR_OK) << env.error();
      // While both fingers touch the cube with the pads at its height, their gap is the cube's
      // width (or more, if it turned): it never closes through the cube.
      if (min_grasp_gap && env.metric("grasped") > 0.5 && std::abs(env.obs[8]) < 0.01)
        *min_grasp_gap = std::min(*min_grasp_gap, env.obs[9] + env.obs[10]);
      if (r.terminated || r.truncated) break;
    }
    EXPECT_EQ(env.metric("error"), 0.0);
    return env.metric("success");
  }
};

TEST_P(FetchEnvTest, SpecLayoutAndDefaultPredicates) {
  auto env = make();
  const hlr_env_spec& s = env->spec();
  ASSERT_EQ(s.observation.dim, 31u);
  ASSERT_EQ(s.action.dim, 4u);
  const char* first25[] = {"grip_x", "grip_y", "grip_z", "object_x", "object_y", "object_z", "object_rel_x",
                           "object_rel_y", "object_rel_z", "finger_left", "finger_right", "object_rot_x",
                           "object_rot_y", "object_rot_z", "object_velp_x", "object_velp_y", "object_velp_z",
                           "object_velr_x", "object_velr_y", "object_velr_z", "grip_velp_x", "grip_velp_y",
                           "grip_velp_z", "finger_left_vel", "finger_right_vel"};
  for (int i = 0; i < 25; ++i) EXPECT_STREQ(s.observation.names[i], first25[i]);
  EXPECT_STREQ(s.observation.names[25], "goal_x");
  EXPECT_STREQ(s.observation.names[28], "goal_distance");
  for (uint32_t i = 0; i < 4; ++i) {
    EXPECT_EQ(s.action.low[i], -1.0);
    EXPECT_EQ(s.action.high[i], 1.0);
  }
  EXPECT_EQ(s.max_episode_steps, 50u);
  ASSERT_EQ(env->skill_count(), 4u);
  const char* skills[] = {"approach", "grab", "lift", "reach"};
  for (int i = 0; i < 4; ++i) EXPECT_EQ(env->skill_names()[i], skills[i]);
  ASSERT_NE(s.success_metric, UINT32_MAX);
  EXPECT_STREQ(s.metric_names[s.success_metric], "success");
  for (const char* m : {"distance", "grasped", "lifted", "object_height", "error"}) EXPECT_NO_THROW(env->metric(m));
  EXPECT_TRUE(env->can_save());
  // Table 9: five binned distances of 12 intervals each, the height pair and the goal pair.
  ASSERT_NE(env->predicate_hint("predicates.interval"), nullptr);
  auto j = nlohmann::json::parse(*env->predicate_hint("predicates.interval"));
  const auto& preds = j.at("predicates");
  ASSERT_EQ(preds.size(), 7u);
  size_t count = 0;
  for (const auto& p : preds) {
    count += p.at("edges").size() - 1;
    for (const auto& f : p.at("features")) EXPECT_NO_THROW(env->feature(f.get<std::string>())) << f;
  }
  EXPECT_EQ(count, 64u);  // P0..P63
  EXPECT_EQ(preds[0].at("edges")[11].get<double>(), 0.026);
  EXPECT_EQ(make("{\"task\": \"pick_lift_place\"}")->spec().max_episode_steps, 100u);
}

TEST_P(FetchEnvTest, ResetObservationLayoutAndUnits) {
  auto env = make();
  for (uint64_t seed = 0; seed < 20; ++seed) {
    ASSERT_EQ(env->reset(seed), HLR_OK) << env->error();
    const auto& o = env->obs;
    EXPECT_NEAR(o[0], 1.342, 1e-6);
    EXPECT_NEAR(o[1], 0.749, 1e-6);
    EXPECT_NEAR(o[2], 0.555, 1e-6);
    EXPECT_NEAR(o[5], 0.425, 1e-6);  // cube centre on the table top
    EXPECT_GE(std::hypot(o[3] - o[0], o[4] - o[1]), 0.1);
    EXPECT_LE(std::abs(o[3] - o[0]), 0.15);
    for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(o[6 + k], o[3 + k] - o[k]);
    EXPECT_NEAR(o[9], 0.05, 1e-9);
    EXPECT_NEAR(o[10], 0.05, 1e-9);
    for (int k = 11; k < 25; ++k) EXPECT_NEAR(o[k], 0.0, 1e-9) << k;
    EXPECT_LE(std::abs(o[25] - 1.342), 0.15);
    EXPECT_LE(std::abs(o[26] - 0.749), 0.15);
    EXPECT_GE(o[27], 0.425 - 1e-9);
    EXPECT_LE(o[27], 0.425 + 0.45);
    EXPECT_NEAR(o[28], std::sqrt(std::pow(o[3] - o[25], 2) + std::pow(o[4] - o[26], 2) + std::pow(o[5] - o[27], 2)), 1e-12);
    EXPECT_GT(o[28], 0.05);
    EXPECT_EQ(o[29], 0.45);
    EXPECT_EQ(o[30], 0.0);
  }
  // One step of +x: the grip moves towards +0.05 m (lagging), velocities are per-step
  // displacements (v * 0.04 s).
  ASSERT_EQ(env->reset(3), HLR_OK);
  const double x0 = env->obs[0];
  const double a[4] = {1, 0, 0, 1};
  hlr_step_result r{};
  ASSERT_EQ(env->step(a, &r), HLR_OK);
  const double dx = env->obs[0] - x0;
  EXPECT_GT(dx, 0.02);
  EXPECT_LT(dx, 0.05);
  EXPECT_GT(env->obs[20], 0.0);
  EXPECT_LT(env->obs[20], 0.05);
  EXPECT_NEAR(env->obs[1], 0.749, 2e-3);
  EXPECT_EQ(r.reward, -1.0);
  EXPECT_EQ(r.terminated, 0u);
}

TEST_P(FetchEnvTest, ScriptedControllerSucceedsAndGraspsHold) {
  auto env = make();
  Policy pol(scripted(), env->spec());
  int ok = 0;
  double min_gap = 1.0;
  for (uint64_t seed = 0; seed < 200; ++seed) ok += scripted_episode(*env, pol, 1000 + seed, &min_gap) > 0.5;
  EXPECT_GE(ok, 190) << GetParam().name;  // >= 95 %
  // Fingers never pass through the cube (side 0.05) beyond the contact softness, and they did
  // squeeze it.
  EXPECT_GT(min_gap, 0.05 - 0.003);
  EXPECT_LT(min_gap, 0.05 + 0.002);
}

TEST_P(FetchEnvTest, CompositeTasks) {
  for (const char* task : {"pick_place_corner", "pick_lift_place"}) {
    auto env = make(std::string("{\"task\": \"") + task + "\"}");
    Policy pol(scripted(), env->spec());
    int ok = 0;
    for (uint64_t seed = 0; seed < 30; ++seed) ok += scripted_episode(*env, pol, seed) > 0.5;
    EXPECT_GE(ok, 28) << task;
    if (std::string(task) == "pick_place_corner") {
      ASSERT_EQ(env->reset(5), HLR_OK);
      EXPECT_NEAR(env->obs[25], 1.342 + 0.15, 1e-9);
      EXPECT_NEAR(env->obs[26], 0.749 - 0.15, 1e-9);
    }
  }
  // pick_lift_place refuses success without the lift: the goal on the table reached by pushing
  // only (grip at cube height, never above the lift height) is not enough.
  auto env = make("{\"task\": \"pick_lift_place\", \"goal_in_air_probability\": 0.0, \"lift_height\": 0.7}");
  Policy pol(scripted(), env->spec());
  EXPECT_EQ(scripted_episode(*env, pol, 2), 1.0);  // the controller lifts first
  ASSERT_EQ(env->reset(2), HLR_OK);
  EXPECT_EQ(env->obs[29], 0.7);
}

// Initiation sets (initiation_sets: true): along the scripted controller's episodes some option
// may always start; at the start only approach; grab once the open gripper is around the cube;
// while the cube is held, not approach (it opens the fingers) but lift or reach; in
// pick_lift_place reach only once the cube has been lifted.
TEST_P(FetchEnvTest, InitiationSetsFollowThePhases) {
  EXPECT_FALSE(make()->has_initiation());  // off by default: the gym has none
  for (const char* task : {"pick_place", "pick_lift_place"}) {
    auto env = make(std::string("{\"initiation_sets\": true, \"task\": \"") + task + "\"}");
    ASSERT_TRUE(env->has_initiation());
    Policy pol(scripted(), env->spec());
    const uint32_t lifted = env->feature("was_lifted");
    std::map<std::vector<uint32_t>, int> seen;
    int ok = 0;
    for (uint64_t seed = 0; seed < 20; ++seed) {
      ASSERT_EQ(env->reset(seed), HLR_OK);
      std::vector<uint32_t> a(4);
      ASSERT_EQ(env->capabilities().skill_available(env->self(), a.data()), HLR_OK) << env->error();
      EXPECT_EQ(a, (std::vector<uint32_t>{1, 0, 0, 0})) << task << " seed " << seed;
      hlr_step_result r{};
      double act[4];
      for (uint32_t s = 0; s < env->spec().max_episode_steps && !r.terminated && !r.truncated; ++s) {
        pol.act(env->obs.data(), act);
        ASSERT_EQ(env->step(act, &r), HLR_OK);
        ASSERT_EQ(env->capabilities().skill_available(env->self(), a.data()), HLR_OK);
        EXPECT_GT(a[0] + a[1] + a[2] + a[3], 0u) << "no option may start, seed " << seed << " step " << s;
        EXPECT_FALSE(a[0] && (a[2] || a[3])) << "approach and a holding option at once";
        if (std::string(task) == "pick_lift_place" && env->obs[lifted] < 0.5) {
          EXPECT_EQ(a[3], 0u) << "reach before the cube was lifted";
        }
        seen[a]++;
      }
      ok += env->metric("success") > 0.5;
    }
    EXPECT_GE(ok, 18) << task;
    auto times = [&](uint32_t a0, uint32_t a1, uint32_t a2, uint32_t a3) { return seen[{a0, a1, a2, a3}]; };
    EXPECT_GT(times(1, 1, 0, 0), 0) << task << ": grab never became available";
    EXPECT_GT(times(0, 0, 1, 0) + times(0, 0, 1, 1), 0) << task << ": lift never available while holding";
    EXPECT_GT(times(0, 0, 0, 1) + times(0, 0, 1, 1), 0) << task << ": reach never available while holding";
  }
}

// The progress reward is the sparse reward plus scale * (Phi(s') - Phi(s)): the same actions give
// the same states, the bonuses telescope to scale * (4 - Phi(start)) on a successful episode
// (Phi(start) = 0: the cube starts more than 15 cm from the grip point), and the stages show up as
// bonus steps of at least half a stage.
TEST_P(FetchEnvTest, ProgressRewardIsPotentialBasedShaping) {
  for (const char* task : {"pick_place", "pick_lift_place"}) {
    const std::string t = std::string("\"task\": \"") + task + "\"";
    auto sparse = make("{" + t + "}");
    auto progress = make("{" + t + ", \"reward\": \"progress\", \"progress_scale\": 5.0}");
    auto zero = make("{" + t + ", \"reward\": \"progress\", \"progress_scale\": 0.0}");
    Policy pol(scripted(), sparse->spec());
    for (uint64_t seed : {3u, 11u}) {
      ASSERT_EQ(sparse->reset(seed), HLR_OK);
      ASSERT_EQ(progress->reset(seed), HLR_OK);
      ASSERT_EQ(zero->reset(seed), HLR_OK);
      double bonus = 0;
      int stage_steps = 0;
      hlr_step_result rs{}, rp{}, rz{};
      double a[4];
      for (uint32_t s = 0; s < sparse->spec().max_episode_steps; ++s) {
        pol.act(sparse->obs.data(), a);
        ASSERT_EQ(sparse->step(a, &rs), HLR_OK);
        ASSERT_EQ(progress->step(a, &rp), HLR_OK);
        ASSERT_EQ(zero->step(a, &rz), HLR_OK);
        ASSERT_EQ(sparse->obs, progress->obs) << task << " step " << s;
        EXPECT_EQ(rz.reward, rs.reward);
        EXPECT_EQ(rp.terminated, rs.terminated);
        bonus += rp.reward - rs.reward;
        stage_steps += rp.reward - rs.reward >= 2.5 - 1e-9;
        if (rs.terminated || rs.truncated) break;
      }
      ASSERT_EQ(sparse->metric("success"), 1.0) << task << " seed " << seed;
      EXPECT_NEAR(bonus, 5.0 * 4.0, 1e-9) << task << " seed " << seed;
      EXPECT_GE(stage_steps, 3) << task << " seed " << seed;  // approached, grasped, raised (, success)
    }
  }
  EXPECT_THROW(make("{\"reward\": \"shaped\"}"), std::runtime_error);
}

TEST_P(FetchEnvTest, DeterministicPerSeedAndInterleaved) {
  auto run = [&](Env& env, uint64_t seed, int steps) {
    std::vector<double> trace;
    EXPECT_EQ(env.reset(seed), HLR_OK);
    Rng rng{seed};
    hlr_step_result r{};
    for (int s = 0; s < steps; ++s) {
      double a[4];
      for (double& x : a) x = rng.uniform(-1, 1);
      EXPECT_EQ(env.step(a, &r), HLR_OK) << env.error();
      trace.insert(trace.end(), env.obs.begin(), env.obs.end());
      if (r.terminated || r.truncated) break;
    }
    return trace;
  };
  auto a = make(), b = make();
  auto t1 = run(*a, 7, 50);
  auto t2 = run(*a, 7, 50);
  ASSERT_EQ(t1.size(), t2.size());
  EXPECT_EQ(0, std::memcmp(t1.data(), t2.data(), t1.size() * sizeof(double)));
  EXPECT_NE(run(*a, 8, 50), t1);
  // Two instances stepped alternately give each its own sequence.
  ASSERT_EQ(a->reset(7), HLR_OK);
  ASSERT_EQ(b->reset(9), HLR_OK);
  Rng ra{7}, rb{9};
  std::vector<double> ta;
  hlr_step_result r{};
  for (int s = 0; s < 50; ++s) {
    double x[4], y[4];
    for (double& v : x) v = ra.uniform(-1, 1);
    for (double& v : y) v = rb.uniform(-1, 1);
    ASSERT_EQ(a->step(x, &r), HLR_OK);
    ta.insert(ta.end(), a->obs.begin(), a->obs.end());
    ASSERT_EQ(b->step(y, &r), HLR_OK);
  }
  EXPECT_EQ(0, std::memcmp(ta.data(), t1.data(), t1.size() * sizeof(double)));
}

TEST_P(FetchEnvTest, SaveRestoreIsBitExact) {
  const std::string cfg = "{\"terminate_on_success\": false}";
  auto env = make(cfg);
  Policy pol(scripted(), env->spec());
  ASSERT_EQ(env->reset(11), HLR_OK);
  hlr_step_result r{};
  double a[4];
  for (int s = 0; s < 12; ++s) {
    pol.act(env->obs.data(), a);
    ASSERT_EQ(env->step(a, &r), HLR_OK);
  }
  std::vector<uint8_t> blob = env->save();
  // The continuation: actions and observations after the save point (mid-grasp).
  std::vector<double> actions, after;
  for (int s = 0; s < 10; ++s) {
    pol.act(env->obs.data(), a);
    ASSERT_EQ(env->step(a, &r), HLR_OK);
    actions.insert(actions.end(), a, a + 4);
    after.insert(after.end(), env->obs.begin(), env->obs.end());
  }
  // Restore into a fresh instance and into the used one; the same actions give the same bits.
  auto fresh = make(cfg);
  for (Env* target : {fresh.get(), env.get()}) {
    ASSERT_EQ(target->capabilities().restore_state(target->self(), blob.data(), blob.size()), HLR_OK) << target->error();
    EXPECT_EQ(target->save(), blob);
    std::vector<double> again;
    for (int s = 0; s < 10; ++s) {
      ASSERT_EQ(target->step(actions.data() + 4 * s, &r), HLR_OK) << target->error();
      again.insert(again.end(), target->obs.begin(), target->obs.end());
    }
    ASSERT_EQ(again.size(), after.size());
    EXPECT_EQ(0, std::memcmp(again.data(), after.data(), after.size() * sizeof(double)));
  }
  // Truncated and foreign blobs are refused.
  EXPECT_EQ(env->capabilities().restore_state(env->self(), blob.data(), blob.size() - 9), HLR_ERR_CORRUPT);
  auto other = make("{\"cube_size\": 0.04, \"terminate_on_success\": false}");
  EXPECT_EQ(other->capabilities().restore_state(other->self(), blob.data(), blob.size()), HLR_ERR_CORRUPT);
  EXPECT_NE(other->error().find("configuration"), std::string::npos) << other->error();
}

TEST_P(FetchEnvTest, CubeSizeChangesTheCube) {
  auto env = make("{\"cube_size\": 0.03}");
  ASSERT_EQ(env->reset(4), HLR_OK);
  EXPECT_NEAR(env->obs[5], 0.4 + 0.015, 1e-6);
  Policy pol(scripted(), env->spec());
  int ok = 0;
  double min_gap = 1.0;
  for (uint64_t seed = 0; seed < 40; ++seed) ok += scripted_episode(*env, pol, seed, &min_gap) > 0.5;
  EXPECT_GE(ok, 36);
  // Grasped fingers now rest on the smaller faces.
  EXPECT_GT(min_gap, 0.03 - 0.003);
  EXPECT_LT(min_gap, 0.03 + 0.002);
  std::string err = hilorl_test::create_failure<hlr_env_api>(engine(), "{\"cube_size\": 0.2}").message;
  EXPECT_NE(err.find("cube_size"), std::string::npos) << err;
}

TEST_P(FetchEnvTest, CubeRestsWithoutAction) {
  auto env = make("{\"max_episode_steps\": 1000, \"terminate_on_success\": false}");
  ASSERT_EQ(env->reset(21), HLR_OK);
  const double x = env->obs[3], y = env->obs[4], z = env->obs[5];
  const double a[4] = {0, 0, 0, 0};
  hlr_step_result r{};
  for (int s = 0; s < 1000; ++s) ASSERT_EQ(env->step(a, &r), HLR_OK) << env->error();
  EXPECT_EQ(r.truncated, 1u);
  EXPECT_LT(std::abs(env->obs[3] - x) + std::abs(env->obs[4] - y), 1e-3);
  EXPECT_LT(std::abs(env->obs[5] - z), 1e-3);
  EXPECT_NEAR(env->obs[2], 0.555, 2e-3);  // the gripper holds its place (gravity compensated)
}

TEST_P(FetchEnvTest, SkillStartStatesAndDoneTests) {
  auto env = make();
  Policy pol(scripted(), env->spec());
  const uint32_t budget[4] = {30, 10, 15, 40};
  for (uint32_t skill = 0; skill < 4; ++skill) {
    int done_count = 0;
    for (uint64_t seed = 0; seed < 20; ++seed) {
      ASSERT_EQ(env->skill_reset(skill, seed), HLR_OK) << env->error();
      const auto& o = env->obs;
      const double rel = std::sqrt(o[6] * o[6] + o[7] * o[7] + o[8] * o[8]);
      switch (skill) {
        case 0:  // approach: the normal start
          EXPECT_GE(std::hypot(o[6], o[7]), 0.1);
          EXPECT_NEAR(o[9], 0.05, 1e-9);
          break;
        case 1:  // grab: open gripper around the cube
          EXPECT_LE(std::abs(o[6]), 0.01);
          EXPECT_LE(std::abs(o[7]), 0.01);
          EXPECT_LT(rel, 0.016);
          EXPECT_GT(o[9], 0.033);
          EXPECT_GT(o[10], 0.033);
          EXPECT_NEAR(o[5], 0.425, 2e-3);
          break;
        case 2:  // lift: cube grasped on the table
          EXPECT_EQ(env->metric("grasped"), 1.0) << seed;
          EXPECT_LT(o[5], 0.45);
          break;
        case 3:  // reach: cube grasped above the lift height
          EXPECT_EQ(env->metric("grasped"), 1.0) << seed;
          EXPECT_GE(o[5], 0.45 + 0.02) << seed;
          EXPECT_EQ(o[30], 1.0);
          break;
      }
      double reward0 = 0;
      uint32_t done = 0;
      hlr_step_result r{};
      double a[4];
      for (uint32_t s = 0; s < budget[skill] && !done; ++s) {
        pol.act(o.data(), a);
        ASSERT_EQ(env->step(a, &r), HLR_OK) << env->error();
        double reward = 0;
        ASSERT_EQ(env->capabilities().skill_status(env->self(), skill, &reward, &done), HLR_OK);
        EXPECT_TRUE(std::isfinite(reward));
        EXPECT_LE(reward, 0.0);
        if (s == 0) reward0 = reward;
        if (done) {
          EXPECT_GE(reward, reward0 - 1e-9) << "skill " << skill;
        }
        if (r.terminated || r.truncated) break;
      }
      done_count += done;
    }
    EXPECT_GE(done_count, 19) << "skill " << skill;
  }
  double reward = 0;
  uint32_t done = 0;
  EXPECT_EQ(env->capabilities().skill_status(env->self(), 4, &reward, &done), HLR_ERR_INVALID_ARGUMENT);
}

// policy.fetch_scripted with a phase is a perfect option: from every start state its skill's
// skill_reset gives (the preset's chained starts), the phase reaches that skill's done within a
// volley of the Fetch preset (15 steps; reach, which carries the cube up to 0.5 m, within 40);
// outside its part it stands still; and the phases hand
// over to each other along the task (approach, grab, then lift and / or reach).
TEST_P(FetchEnvTest, ScriptedPhasesArePerfectOptions) {
  const char* const phases[4] = {"approach", "grab", "lift", "reach"};
  for (const char* task : {"pick_place", "pick_lift_place"}) {
    auto env = make(std::string("{\"chained_skill_starts\": true, \"task\": \"") + task + "\"}");
    std::vector<std::unique_ptr<Policy>> pol;
    for (const char* ph : phases)
      pol.push_back(std::make_unique<Policy>(scripted(), env->spec(),
                                             std::string("{\"phase\": \"") + ph + "\"}"));
    // Runs option k until its skill is done (at most `budget` steps); returns the steps taken or
    // 0 if it was not done.
    auto run = [&](uint32_t k, uint32_t budget) -> uint32_t {
      hlr_step_result r{};
      double a[4], reward = 0;
      uint32_t done = 0;
      for (uint32_t s = 1; s <= budget; ++s) {
        pol[k]->act(env->obs.data(), a);
        EXPECT_EQ(env->step(a, &r), HLR_OK) << env->error();
        EXPECT_EQ(env->capabilities().skill_status(env->self(), k, &reward, &done), HLR_OK);
        if (done) return s;
        if (r.terminated || r.truncated) return 0;
      }
      return 0;
    };
    for (uint32_t k = 0; k < 4; ++k)
      for (uint64_t seed = 0; seed < 10; ++seed) {
        ASSERT_EQ(env->skill_reset(k, seed), HLR_OK) << env->error();
        EXPECT_GT(run(k, k == 3 ? 40 : 15), 0u) << task << ": " << phases[k] << " from its start, seed " << seed;
        EXPECT_EQ(env->metric("error"), 0.0);
      }
    // Outside its part: grab, lift and reach at the normal start (far from the cube) hold the
    // gripper and the cube where they are.
    for (uint32_t k = 1; k < 4; ++k) {
      ASSERT_EQ(env->reset(3), HLR_OK);
      const std::vector<double> before = env->obs;
      EXPECT_EQ(run(k, 5), 0u) << phases[k];
      for (int i = 0; i < 6; ++i) EXPECT_NEAR(env->obs[i], before[i], 2e-3) << phases[k] << " moved feature " << i;
    }
    // Along the task: approach, grab, (lift,) reach, each until its done, complete the episode.
    const bool composite = std::string(task) != "pick_place";
    int ok = 0;
    for (uint64_t seed = 100; seed < 110; ++seed) {
      ASSERT_EQ(env->reset(seed), HLR_OK);
      bool chained = run(0, 15) && run(1, 15) && (!composite || run(2, 15)) && run(3, 40);
      ok += chained && env->metric("success") > 0.5;
    }
    EXPECT_EQ(ok, 10) << task;
  }
  const std::string err = hilorl_test::create_failure<hlr_policy_api>(scripted(), R"({"phase": "carry"})").message;
  EXPECT_NE(err.find("phase"), std::string::npos) << err;
}

TEST_P(FetchEnvTest, BadInputAndLostCube) {
  auto env = make();
  ASSERT_EQ(env->reset(1), HLR_OK);
  hlr_step_result r{};
  const double nan_action[4] = {0, std::nan(""), 0, 0};
  EXPECT_EQ(env->step(nan_action, &r), HLR_ERR_NUMERIC);
  // Out-of-range actions are clipped: 5 acts as 1.
  auto twin = make();
  ASSERT_EQ(twin->reset(1), HLR_OK);
  const double big[4] = {5, -3, 2, 9}, unit[4] = {1, -1, 1, 1};
  ASSERT_EQ(env->step(big, &r), HLR_OK);
  ASSERT_EQ(twin->step(unit, &r), HLR_OK);
  EXPECT_EQ(env->obs, twin->obs);
  std::string err = hilorl_test::create_failure<hlr_env_api>(engine(), "{\"cube_sise\": 0.03}").message;
  EXPECT_NE(err.find("cube_sise"), std::string::npos) << err;
  EXPECT_NE(err.find("cube_size"), std::string::npos) << err;
  err = hilorl_test::create_failure<hlr_env_api>(engine(), "{\"task\": \"stack\"}").message;
  EXPECT_NE(err.find("task"), std::string::npos) << err;
  // Carry the cube past the table edge and drop it: the episode ends with the error metric and
  // a finite observation.
  auto lost = make("{\"max_episode_steps\": 200}");
  ASSERT_EQ(lost->skill_reset(3, 2), HLR_OK);
  bool ended = false;
  int steps = 0;
  for (int s = 0; s < 60 && !ended; ++s) {
    const double carry[4] = {1, 0, 0, -1}, drop[4] = {0, 0, 0, 1};
    ASSERT_EQ(lost->step(lost->obs[0] < 1.59 ? carry : drop, &r), HLR_OK) << lost->error();
    ended = r.terminated;
    ++steps;
  }
  EXPECT_TRUE(ended);
  // Losing the cube costs -1 for this step and each step left, as running out the clock would.
  EXPECT_EQ(r.reward, -static_cast<double>(200 - (steps - 1)));
  EXPECT_EQ(lost->metric("error"), 1.0);
  EXPECT_EQ(lost->metric("success"), 0.0);
  for (double v : lost->obs) EXPECT_TRUE(std::isfinite(v));
  EXPECT_EQ(lost->step(unit, &r), HLR_ERR_STATE);
  // Render works.
  uint64_t size = 0;
  ASSERT_EQ(env->capabilities().render_svg(env->self(), nullptr, 0, &size), HLR_ERR_BUFFER_TOO_SMALL);
  std::string svg(size, '\0');
  ASSERT_EQ(env->capabilities().render_svg(env->self(), svg.data(), size, &size), HLR_OK);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
}

TEST_P(FetchEnvTest, StepDoesNotAllocateAfterWarmUp) {
  auto env = make();
  Policy pol(scripted(), env->spec());
  ASSERT_EQ(env->reset(5), HLR_OK);
  hlr_step_result r{};
  double a[4];
  std::vector<double> metrics(env->spec().metric_count);
  for (int s = 0; s < 5; ++s) {
    pol.act(env->obs.data(), a);
    ASSERT_EQ(env->step(a, &r), HLR_OK);
  }
  // Through the grasp and the carry: contacts come and go, nothing is allocated.
  const uint64_t before = g_news.load();
  hlr_status worst = HLR_OK;
  for (int s = 0; s < 30 && !r.terminated; ++s) {
    pol.act(env->obs.data(), a);
    worst |= env->step(a, &r);
    double reward = 0;
    uint32_t done = 0;
    worst |= env->capabilities().skill_status(env->self(), 2, &reward, &done);
    worst |= env->api()->metrics(env->self(), metrics.data());
  }
  const uint64_t after = g_news.load();
  EXPECT_EQ(worst, HLR_OK);
  EXPECT_EQ(after - before, 0u);
}

INSTANTIATE_TEST_SUITE_P(Engines, FetchEnvTest,
                         ::testing::Values(Engine{"bullet", HLR_FETCH_BULLET_PLUGIN, "env.fetch_bullet"},
                                           Engine{"ode", HLR_FETCH_ODE_PLUGIN, "env.fetch_ode"}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace

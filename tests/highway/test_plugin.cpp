// env.highway through the C ABI, loaded by the core's registry as the runtime loads it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../common/plugin_component.hpp"

namespace {

const hilorl::ComponentRecord& highway() { return hilorl_test::component(HIGHWAY_PLUGIN_PATH, "env.highway"); }

struct Env : hilorl::Environment {
  explicit Env(const char* config) : Environment(highway(), config, hilorl::default_host()) {}
};

}  // namespace

TEST(Plugin, LoadsAndDescribesItself) {
  EXPECT_EQ(highway().component->kind, HLR_KIND_ENV);
  const auto defaults = nlohmann::json::parse(highway().component->default_config_json);
  EXPECT_EQ(defaults.at("scenario"), "highway");
  EXPECT_EQ(defaults.at("lanes_count"), 4);
  EXPECT_EQ(defaults.at("policy_frequency"), 5);

  Env env("{}");
  const hlr_env_spec& s = env.spec();
  EXPECT_EQ(s.observation.dim, 31u);
  EXPECT_STREQ(s.observation.names[0], "ego_present");
  EXPECT_STREQ(s.observation.names[6], "ahead_x");
  EXPECT_STREQ(s.observation.names[25], "l0");
  EXPECT_STREQ(s.observation.names[26], "l1");
  EXPECT_EQ(s.action.dim, 2u);
  EXPECT_EQ(s.max_episode_steps, 100u);
  EXPECT_TRUE(env.capabilities().extensions);
  EXPECT_TRUE(env.can_save() && env.can_render() && env.has_initiation());
  const char* metrics[] = {"crashed", "speed", "forward_speed", "lane", "target_lane", "success", "distance"};
  ASSERT_EQ(s.metric_count, 7u);
  for (uint32_t i = 0; i < 7; ++i) EXPECT_STREQ(s.metric_names[i], metrics[i]);
  EXPECT_EQ(s.success_metric, 5u);
  const char* skills[] = {"accelerate", "decelerate", "merge_left", "merge_right"};
  ASSERT_EQ(env.skill_count(), 4u);
  for (uint32_t i = 0; i < 4; ++i) EXPECT_EQ(env.skill_names()[i], skills[i]);
}

TEST(Plugin, DefaultPredicatesAreTable8) {
  Env env("{}");
  ASSERT_NE(env.predicate_hint("predicates.interval"), nullptr);
  const auto j = nlohmann::json::parse(*env.predicate_hint("predicates.interval"));
  const auto& p = j.at("predicates");
  // 5 flags (ego, ahead, behind, left, right) + 16 interval groups + l0 - l1 + 2 road edges
  // + 4 side-car signs.
  ASSERT_EQ(p.size(), 28u);
  uint32_t count = 0;
  for (const auto& q : p) count += q.contains("flag") ? 1 : static_cast<uint32_t>(q.at("edges").size() - 1);
  EXPECT_EQ(count, 94u);  // the paper's P_{0,0} .. P_{0,87} plus P_{0,88} .. P_{0,93}
  EXPECT_EQ(p[24].at("name"), "left_ahead");
  EXPECT_EQ(p[24].at("features"), nlohmann::json::parse("[16]"));
  EXPECT_EQ(p[25].at("name"), "left_faster");
  EXPECT_EQ(p[25].at("features"), nlohmann::json::parse("[18, 3]"));
  EXPECT_EQ(p[27].at("name"), "right_faster");
  EXPECT_EQ(p[1].at("flag"), 5);
  EXPECT_EQ(p[5].at("name"), "dx_ahead");
  EXPECT_EQ(p[5].at("features"), nlohmann::json::parse("[1, 6]"));
  EXPECT_EQ(p[5].at("edges"), nlohmann::json::parse(R"([0, 1, 2.5, 5, 10, "inf"])"));
  EXPECT_EQ(p[13].at("name"), "dvx_ahead");
  EXPECT_EQ(p[13].at("edges"), nlohmann::json::parse(R"([0, 0.5, 1, 3, 6, "inf"])"));
  EXPECT_EQ(p[21].at("features"), nlohmann::json::parse("[25, 26]"));
  EXPECT_EQ(p[21].at("edges"), nlohmann::json::parse(R"(["-inf", -0.1, 0.1, "inf"])"));
  for (const auto& q : p) {
    if (!q.contains("features")) continue;
    for (const auto& f : q.at("features")) EXPECT_LT(f.get<uint32_t>(), env.obs_dim());
  }
}

TEST(Plugin, BadConfigsNameTheKey) {
  struct Case {
    const char* config;
    const char* needle;
  } cases[] = {{R"({"lanes_count": -1})", "lanes_count"},
               {R"({"simulation_frequency": 0})", "simulation_frequency"},
               {R"({"lane_count": 3})", "did you mean 'lanes_count'"},
               {R"({"scenario": "city"})", "scenario"},
               {R"({"vehicles_count": "many"})", "vehicles_count"},
               {R"({"reward_speed_range": [30]})", "reward_speed_range"},
               {R"({"offroad_terminal": 1})", "offroad_terminal"},
               {R"({"merge_safe_braking": 0})", "merge_safe_braking"},
               {R"({"accelerate_headway": 0})", "accelerate_headway"},
               {R"({"accelerate_holds_lane": "yes"})", "accelerate_holds_lane"},
               {R"({"compat": "highway-env-1.12"})", "env.highway.compat: \"highway-env-1.12\" is not one of \"none\", \"highway-env\""},
               {R"({"compat": true})", "env.highway.compat"},
               {R"({"compat": "highway-env", "steering_mode": "lateral_speed"})", "env.highway.steering_mode: must be \"angle\" with compat"},
               {"{not json", "JSON"}};
  for (const auto& c : cases) {
    const hilorl_test::CreateFailure failed = hilorl_test::create_failure<hlr_env_api>(highway(), c.config);
    EXPECT_EQ(failed.status, HLR_ERR_INVALID_ARGUMENT) << c.config;
    EXPECT_NE(failed.message.find(c.needle), std::string::npos) << c.config << " -> " << failed.message;
  }
  EXPECT_NO_THROW(Env(R"({"scenario": "overtake", "observation": "kinematics", "initial_lane_id": 1, "collision_culling": "fcl_broadphase"})"));
  EXPECT_NO_THROW(Env(R"({"compat": "highway-env", "observation": "kinematics", "policy_frequency": 1, "duration": 40,
                          "offroad_terminal": false, "ego_speed_range": [-40, 40]})"));
}

TEST(Plugin, StepsClipsRejectsNaNAndTruncates) {
  Env a("{}"), b("{}");
  std::vector<double> oa(31), ob(31);
  ASSERT_EQ(a.api()->reset(a.self(), 4, oa.data()), HLR_OK);
  ASSERT_EQ(b.api()->reset(b.self(), 4, ob.data()), HLR_OK);
  EXPECT_EQ(oa, ob);
  hlr_step_result ra{sizeof(hlr_step_result), 0, 0, 0}, rb = ra;
  const double big[2] = {7.0, 0.0}, one[2] = {1.0, 0.0};
  ASSERT_EQ(a.api()->step(a.self(), big, oa.data(), &ra), HLR_OK);
  ASSERT_EQ(b.api()->step(b.self(), one, ob.data(), &rb), HLR_OK);
  EXPECT_EQ(oa, ob);  // clipped to the bounds
  EXPECT_EQ(ra.reward, rb.reward);
  const double nan[2] = {std::numeric_limits<double>::quiet_NaN(), 0};
  std::vector<uint8_t> before(1 << 16), after(1 << 16);
  uint64_t n1 = 0, n2 = 0;
  ASSERT_EQ(a.capabilities().save_state(a.self(), before.data(), before.size(), &n1), HLR_OK);
  EXPECT_EQ(a.api()->step(a.self(), nan, oa.data(), &ra), HLR_ERR_NUMERIC);
  EXPECT_NE(hilorl_test::last_error(a).find("acceleration"), std::string::npos);
  ASSERT_EQ(a.capabilities().save_state(a.self(), after.data(), after.size(), &n2), HLR_OK);
  before.resize(n1), after.resize(n2);
  EXPECT_EQ(before, after);  // the state is untouched
  // Braking keeps the episode alive until the time limit truncates it at step 100.
  const double brake[2] = {-1, 0};
  uint32_t steps = 1;
  hlr_step_result r{sizeof(hlr_step_result), 0, 0, 0};
  while (!r.terminated && !r.truncated) {
    ASSERT_EQ(a.api()->step(a.self(), brake, oa.data(), &r), HLR_OK);
    ++steps;
  }
  EXPECT_EQ(steps, 100u);
  EXPECT_EQ(r.truncated, 1u);
  EXPECT_EQ(a.api()->step(a.self(), brake, oa.data(), &r), HLR_ERR_STATE);
  std::vector<double> m(7);
  ASSERT_EQ(a.api()->metrics(a.self(), m.data()), HLR_OK);
  EXPECT_EQ(m[0], 0.0);
  EXPECT_EQ(m[5], 1.0);  // survived the episode: success on the highway
}

TEST(Plugin, SaveRestoreAndRenderThroughTheAbi) {
  Env a("{}"), b("{}");
  std::vector<double> oa(31), ob(31);
  ASSERT_EQ(a.api()->reset(a.self(), 9, oa.data()), HLR_OK);
  const double act[2] = {0.2, 0.01};
  hlr_step_result r{sizeof(hlr_step_result), 0, 0, 0};
  for (int t = 0; t < 5; ++t) ASSERT_EQ(a.api()->step(a.self(), act, oa.data(), &r), HLR_OK);
  uint64_t size = 0;
  EXPECT_EQ(a.capabilities().save_state(a.self(), nullptr, 0, &size), HLR_ERR_BUFFER_TOO_SMALL);
  std::vector<uint8_t> blob(size);
  ASSERT_EQ(a.capabilities().save_state(a.self(), blob.data(), blob.size(), &size), HLR_OK);
  ASSERT_EQ(b.capabilities().restore_state(b.self(), blob.data(), blob.size()), HLR_OK);
  hlr_step_result rb = r;
  ASSERT_EQ(a.api()->step(a.self(), act, oa.data(), &r), HLR_OK);
  ASSERT_EQ(b.api()->step(b.self(), act, ob.data(), &rb), HLR_OK);
  EXPECT_EQ(oa, ob);
  EXPECT_EQ(r.reward, rb.reward);
  std::vector<uint8_t> junk(blob.size(), 0xab);
  EXPECT_EQ(b.capabilities().restore_state(b.self(), junk.data(), junk.size()), HLR_ERR_CORRUPT);

  uint64_t n = 0;
  EXPECT_EQ(a.capabilities().render_svg(a.self(), nullptr, 0, &n), HLR_ERR_BUFFER_TOO_SMALL);
  std::string svg(n, '\0');
  ASSERT_EQ(a.capabilities().render_svg(a.self(), svg.data(), svg.size(), &n), HLR_OK);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("ego 0"), std::string::npos);
  EXPECT_NE(svg.find("car "), std::string::npos);
}

TEST(Plugin, SkillsThroughTheAbi) {
  Env env("{}");
  std::vector<double> o(31);
  for (uint32_t k = 0; k < 4; ++k) {
    ASSERT_EQ(env.capabilities().skill_reset(env.self(), k, 3, o.data()), HLR_OK) << hilorl_test::last_error(env);
    const double act[2] = {0, 0};
    hlr_step_result r{sizeof(hlr_step_result), 0, 0, 0};
    ASSERT_EQ(env.api()->step(env.self(), act, o.data(), &r), HLR_OK);
    double reward = 0;
    uint32_t done = 7;
    ASSERT_EQ(env.capabilities().skill_status(env.self(), k, &reward, &done), HLR_OK);
    EXPECT_TRUE(std::isfinite(reward));
    EXPECT_LE(done, 1u);
  }
  EXPECT_EQ(env.capabilities().skill_reset(env.self(), 4, 3, o.data()), HLR_ERR_INVALID_ARGUMENT);
  // Initiation sets: declared, and the lane keepers may always start.
  EXPECT_TRUE(env.has_initiation());
  ASSERT_EQ(env.api()->reset(env.self(), 5, o.data()), HLR_OK);
  uint32_t available[4] = {7, 7, 7, 7};
  ASSERT_EQ(env.capabilities().skill_available(env.self(), available), HLR_OK) << hilorl_test::last_error(env);
  EXPECT_EQ(available[0], 1u);
  EXPECT_EQ(available[1], 1u);
  for (uint32_t a : available) EXPECT_LE(a, 1u);
  EXPECT_EQ(env.capabilities().skill_available(env.self(), nullptr), HLR_ERR_INVALID_ARGUMENT);
  Env one(R"({"lanes_count": 1})");
  EXPECT_EQ(one.skill_count(), 2u);  // no lane to merge into
  ASSERT_EQ(one.api()->reset(one.self(), 5, o.data()), HLR_OK);
  uint32_t keepers[2] = {0, 0};
  ASSERT_EQ(one.capabilities().skill_available(one.self(), keepers), HLR_OK);
  EXPECT_EQ(keepers[0] + keepers[1], 2u);
}

// The embedding API's environment queries, buffer lengths, seeding, render, save / restore,
// predicate generators and in-process registration.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "hilorl/hilorl.h"

namespace {

struct Runtime {
  hilorl_runtime* rt = hilorl_runtime_create();
  Runtime() { EXPECT_EQ(hilorl_runtime_load_search_path(rt), HLR_OK) << hilorl_runtime_last_error(rt); }
  ~Runtime() { hilorl_runtime_destroy(rt); }
};

bool has(const char* text, const std::string& part) { return std::string(text).find(part) != std::string::npos; }

std::vector<double> episode(hilorl_env* env, uint32_t flags, uint64_t seed, int steps) {
  const uint32_t od = hilorl_env_space_dim(env, HILORL_SPACE_OBSERVATION);
  std::vector<double> obs(od), out;
  EXPECT_EQ(hilorl_env_reset_ex(env, flags, seed, obs.data(), od), HLR_OK) << hilorl_env_last_error(env);
  out = obs;
  const double act[2] = {0.7, -0.3};
  for (int i = 0; i < steps; ++i) {
    double r = 0;
    EXPECT_EQ(hilorl_env_step_ex(env, act, 2, obs.data(), od, &r, nullptr, nullptr), HLR_OK) << hilorl_env_last_error(env);
    out.insert(out.end(), obs.begin(), obs.end());
    out.push_back(r);
  }
  return out;
}

}  // namespace

TEST(CApiEnv, SpacesMetricsSkillsAndConfigWithoutTheAbiStructs) {
  Runtime r;
  hilorl_env* env = hilorl_env_create(r.rt, "env.waypoints", "{\"max_steps\": 40}");
  ASSERT_NE(env, nullptr) << hilorl_runtime_last_error(r.rt);
  EXPECT_EQ(hilorl_env_space_dim(env, HILORL_SPACE_OBSERVATION), 9u);
  EXPECT_EQ(hilorl_env_space_dim(env, HILORL_SPACE_ACTION), 2u);
  EXPECT_EQ(hilorl_env_space_dim(env, 7), 0u);
  double lo[2], hi[2];
  ASSERT_EQ(hilorl_env_space_bounds(env, HILORL_SPACE_ACTION, lo, hi, 2), HLR_OK);
  EXPECT_EQ(lo[0], -1.0);
  EXPECT_EQ(hi[1], 1.0);
  EXPECT_EQ(hilorl_env_space_bounds(env, HILORL_SPACE_ACTION, lo, hi, 3), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_env_last_error(env), "the action bounds has 3 elements, expected 2")) << hilorl_env_last_error(env);
  EXPECT_STREQ(hilorl_env_space_name(env, HILORL_SPACE_OBSERVATION, 0), "x");
  EXPECT_STREQ(hilorl_env_space_name(env, HILORL_SPACE_ACTION, 1), "vy");
  EXPECT_EQ(hilorl_env_space_name(env, HILORL_SPACE_ACTION, 2), nullptr);
  EXPECT_STREQ(hilorl_env_space_doc(env, HILORL_SPACE_OBSERVATION, 0), "the point's x");
  EXPECT_EQ(hilorl_env_max_episode_steps(env), 40u);
  EXPECT_EQ(hilorl_env_capabilities(env), HILORL_ENV_CAN_RENDER | HILORL_ENV_CAN_SAVE | HILORL_ENV_HAS_SKILLS);
  ASSERT_EQ(hilorl_env_metric_count(env), 4u);
  EXPECT_STREQ(hilorl_env_metric_name(env, 0), "success");
  EXPECT_EQ(hilorl_env_metric_name(env, 4), nullptr);
  EXPECT_EQ(hilorl_env_success_metric(env), 0u);
  ASSERT_EQ(hilorl_env_skill_count(env), 2u);
  const char *name = nullptr, *desc = nullptr;
  ASSERT_EQ(hilorl_env_skill(env, 1, &name, &desc), HLR_OK);
  EXPECT_STREQ(name, "go_to_b");
  EXPECT_STREQ(desc, "Move to waypoint B.");
  EXPECT_EQ(hilorl_env_skill(env, 2, &name, &desc), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_env_last_error(env), "index 2 is out of range (2 skills)"));
  EXPECT_TRUE(has(hilorl_env_config(env), "\"max_steps\":40")) << hilorl_env_config(env);
  EXPECT_TRUE(has(hilorl_env_config(env), "\"radius\":0.15")) << hilorl_env_config(env);

  hilorl_component_info info{};
  info.struct_size = sizeof info;
  ASSERT_EQ(hilorl_runtime_find_component(r.rt, "env.waypoints", &info), HLR_OK);
  EXPECT_EQ(info.struct_size, sizeof info);
  EXPECT_TRUE(has(info.default_config_json, "\"max_steps\": 60")) << info.default_config_json;
  EXPECT_TRUE(has(info.config_docs_json, "the episode's step limit"));
  // An older caller's struct gets only the fields it knows.
  hilorl_component_info old{};
  old.struct_size = offsetof(hilorl_component_info, default_config_json);
  ASSERT_EQ(hilorl_runtime_find_component(r.rt, "env.waypoints", &old), HLR_OK);
  EXPECT_EQ(old.default_config_json, nullptr);
  EXPECT_EQ(hilorl_runtime_find_component(r.rt, "env.nope", &info), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_runtime_last_error(r.rt), "no component with id 'env.nope' is loaded (loaded: "));
  hilorl_env_destroy(env);
  hilorl_env* pendulum = hilorl_env_create(r.rt, "env.pendulum", nullptr);
  ASSERT_NE(pendulum, nullptr);
  EXPECT_EQ(hilorl_env_capabilities(pendulum) & HILORL_ENV_CAN_RENDER, 0u);
  uint64_t size = 0;
  EXPECT_EQ(hilorl_env_render_svg(pendulum, nullptr, 0, &size), HLR_ERR_UNSUPPORTED);
  EXPECT_TRUE(has(hilorl_env_last_error(pendulum), "env.pendulum: render: the environment cannot render"));
  hilorl_env_destroy(pendulum);
}

TEST(CApiEnv, CreationFailuresKeepTheirStatus) {
  Runtime r;
  EXPECT_EQ(hilorl_env_create(r.rt, "env.nope", nullptr), nullptr);
  EXPECT_EQ(hilorl_runtime_last_status(r.rt), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(hilorl_env_create(r.rt, "env.waypoints", "{\"radus\": 1}"), nullptr);
  EXPECT_EQ(hilorl_runtime_last_status(r.rt), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_runtime_last_error(r.rt), "radus")) << hilorl_runtime_last_error(r.rt);
  hilorl_env* env = hilorl_env_create(r.rt, "env.waypoints", nullptr);
  ASSERT_NE(env, nullptr);
  EXPECT_EQ(hilorl_runtime_last_status(r.rt), HLR_OK);
  hilorl_env_destroy(env);
}

TEST(CApiEnv, BufferLengthsNonFiniteActionsAndEndedEpisodesAreNamed) {
  Runtime r;
  hilorl_env* env = hilorl_env_create(r.rt, "env.waypoints", "{\"max_steps\": 3}");
  ASSERT_NE(env, nullptr);
  std::vector<double> obs(9);
  EXPECT_EQ(hilorl_env_reset_ex(env, 0, 1, obs.data(), 8), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_env_last_error(env), "hilorl_env_reset_ex: obs has 8 elements, expected 9"));
  EXPECT_EQ(hilorl_env_reset_ex(env, 8, 1, obs.data(), 9), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_env_last_error(env), "unknown flag bits 0x8"));
  ASSERT_EQ(hilorl_env_reset_ex(env, 0, 1, obs.data(), 9), HLR_OK);
  double act[3] = {0, 0, 0};
  EXPECT_EQ(hilorl_env_step_ex(env, act, 3, obs.data(), 9, nullptr, nullptr, nullptr), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_env_last_error(env), "action has 3 elements, expected 2"));
  act[1] = std::nan("");
  EXPECT_EQ(hilorl_env_step_ex(env, act, 2, obs.data(), 9, nullptr, nullptr, nullptr), HLR_ERR_NUMERIC);
  EXPECT_TRUE(has(hilorl_env_last_error(env), "env.waypoints: step: action[1 (vy)] is NaN")) << hilorl_env_last_error(env);
  act[1] = 0;
  uint32_t term = 0, trunc = 0;
  for (int i = 0; i < 3; ++i) ASSERT_EQ(hilorl_env_step_ex(env, act, 2, obs.data(), 9, nullptr, &term, &trunc), HLR_OK);
  EXPECT_EQ(trunc, 1u);
  EXPECT_EQ(hilorl_env_step_ex(env, act, 2, obs.data(), 9, nullptr, nullptr, nullptr), HLR_ERR_STATE);
  std::vector<double> m(4);
  EXPECT_EQ(hilorl_env_metrics_ex(env, m.data(), 3), HLR_ERR_INVALID_ARGUMENT);
  ASSERT_EQ(hilorl_env_metrics_ex(env, m.data(), 4), HLR_OK);
  EXPECT_EQ(m[3], 3.0);  // steps
  hilorl_env_destroy(env);
}

TEST(CApiEnv, UnseededResetsContinueTheLastSeededStream) {
  Runtime r;
  hilorl_env* a = hilorl_env_create(r.rt, "env.waypoints", nullptr);
  hilorl_env* b = hilorl_env_create(r.rt, "env.waypoints", nullptr);
  ASSERT_TRUE(a && b);
  // A seeded reset is the same episode as the plain reset with that seed.
  std::vector<double> obs(9), plain(9);
  ASSERT_EQ(hilorl_env_reset(b, 42, plain.data()), HLR_OK);
  ASSERT_EQ(hilorl_env_reset_ex(a, 0, 42, obs.data(), 9), HLR_OK);
  EXPECT_EQ(obs, plain);
  EXPECT_EQ(hilorl_env_episode_seed(a), 42u);
  // seed, unseeded, unseeded: the same three episodes on both.
  std::vector<std::vector<double>> ea, eb;
  std::vector<uint64_t> sa, sb;
  for (hilorl_env* e : {a, b}) {
    auto& ep = e == a ? ea : eb;
    auto& seeds = e == a ? sa : sb;
    ep.push_back(episode(e, 0, 5, 4));
    for (int k = 0; k < 2; ++k) {
      ep.push_back(episode(e, HILORL_RESET_UNSEEDED, 0, 4));
      seeds.push_back(hilorl_env_episode_seed(e));
    }
  }
  EXPECT_EQ(ea, eb);
  EXPECT_EQ(sa, sb);
  EXPECT_NE(sa[0], sa[1]);
  EXPECT_NE(ea[1], ea[2]);
  hilorl_env_destroy(a);
  hilorl_env_destroy(b);
}

TEST(CApiEnv, RenderAndSaveRestoreUseTheTwoCallIdiom) {
  Runtime r;
  hilorl_env* env = hilorl_env_create(r.rt, "env.waypoints", nullptr);
  ASSERT_NE(env, nullptr);
  std::vector<double> obs(9), o1(9), o2(9);
  ASSERT_EQ(hilorl_env_reset_ex(env, 0, 3, obs.data(), 9), HLR_OK);
  uint64_t size = 0;
  ASSERT_EQ(hilorl_env_render_svg(env, nullptr, 0, &size), HLR_ERR_BUFFER_TOO_SMALL);
  std::string svg(size, '\0');
  ASSERT_EQ(hilorl_env_render_svg(env, svg.data(), size, &size), HLR_OK);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u) << svg.substr(0, 40);
  EXPECT_EQ(svg.back(), '\0');

  const double act[2] = {0.5, 0.5};
  ASSERT_EQ(hilorl_env_step_ex(env, act, 2, obs.data(), 9, nullptr, nullptr, nullptr), HLR_OK);
  ASSERT_EQ(hilorl_env_save(env, nullptr, 0, &size), HLR_ERR_BUFFER_TOO_SMALL);
  std::vector<uint8_t> blob(size);
  ASSERT_EQ(hilorl_env_save(env, blob.data(), blob.size(), &size), HLR_OK);
  ASSERT_EQ(hilorl_env_step_ex(env, act, 2, o1.data(), 9, nullptr, nullptr, nullptr), HLR_OK);
  hilorl_env* other = hilorl_env_create(r.rt, "env.waypoints", nullptr);
  ASSERT_EQ(hilorl_env_restore(other, blob.data(), blob.size()), HLR_OK) << hilorl_env_last_error(other);
  EXPECT_EQ(hilorl_env_episode_seed(other), 3u);
  ASSERT_EQ(hilorl_env_step_ex(other, act, 2, o2.data(), 9, nullptr, nullptr, nullptr), HLR_OK);
  EXPECT_EQ(o1, o2);
  blob[blob.size() / 2] ^= 0x40;
  EXPECT_EQ(hilorl_env_restore(other, blob.data(), blob.size()), HLR_ERR_CORRUPT);
  EXPECT_TRUE(has(hilorl_env_last_error(other), "checksum mismatch")) << hilorl_env_last_error(other);
  EXPECT_EQ(hilorl_env_restore(other, blob.data(), 3), HLR_ERR_CORRUPT);
  hilorl_env_destroy(other);
  hilorl_env_destroy(env);
}

namespace {

// A predicate generator defined by the host itself: "x > 0" over the first feature.
struct Positive {
  std::string error;
};
const uint32_t kSource = 0;
void pos_destroy(void* self) { delete static_cast<Positive*>(self); }
const char* pos_last_error(void* self) { return static_cast<Positive*>(self)->error.c_str(); }
hlr_status pos_bind(void*, const hlr_box* box) { return box->dim > 0 ? HLR_OK : HLR_ERR_INVALID_ARGUMENT; }
uint32_t pos_count(void*) { return 1; }
hlr_status pos_describe(void* self, uint32_t i, hlr_predicate_info* out) {
  if (i != 0) {
    static_cast<Positive*>(self)->error = "index out of range";
    return HLR_ERR_INVALID_ARGUMENT;
  }
  hlr_predicate_info info{sizeof info, "x_positive", "x > 0", 1, &kSource};
  std::memcpy(out, &info, std::min<size_t>(out->struct_size, sizeof info));
  return HLR_OK;
}
hlr_status pos_evaluate(void*, uint32_t batch, const double* obs, double* out) {
  for (uint32_t b = 0; b < batch; ++b) out[b] = obs[b * 9] > 0 ? 1.0 : 0.0;
  return HLR_OK;
}
hlr_status pos_create(const char*, const hlr_host*, void** self, char*, uint32_t) {
  *self = new Positive();
  return HLR_OK;
}
const hlr_predicates_api kPosApi = {sizeof(hlr_predicates_api), pos_destroy, pos_last_error, pos_bind,
                                    pos_count, pos_describe, pos_evaluate};
const hlr_component kPosComponent = {sizeof(hlr_component), HLR_KIND_PREDICATES, "predicates.host_positive",
                                     "x > 0, defined by the host", "{}", pos_create, &kPosApi};
int g_deinit_calls = 0;
void pos_deinit() { ++g_deinit_calls; }
const hlr_plugin kPosPlugin = {sizeof(hlr_plugin), HLR_ABI_VERSION_INIT, "host-positive", "1.0", nullptr, pos_deinit,
                               1, &kPosComponent, nullptr};

}  // namespace

TEST(CApiEnv, AHostRegistersItsOwnComponentsAndUsesThemLikeAPlugins) {
  g_deinit_calls = 0;
  {
    Runtime r;
    ASSERT_EQ(hilorl_runtime_register_plugin(r.rt, &kPosPlugin, "host"), HLR_OK) << hilorl_runtime_last_error(r.rt);
    EXPECT_EQ(hilorl_runtime_register_plugin(r.rt, &kPosPlugin, "host"), HLR_ERR_INVALID_ARGUMENT);
    EXPECT_TRUE(has(hilorl_runtime_last_error(r.rt), "an in-process plugin named 'host' is already registered"));
    EXPECT_EQ(hilorl_runtime_register_plugin(r.rt, &kPosPlugin, "again"), HLR_ERR_INVALID_ARGUMENT);
    EXPECT_TRUE(has(hilorl_runtime_last_error(r.rt), "duplicate component id 'predicates.host_positive'"))
        << hilorl_runtime_last_error(r.rt);
    EXPECT_EQ(g_deinit_calls, 1);  // the refused one, as a refused file is unloaded
    hlr_plugin foreign = kPosPlugin;
    foreign.abi.major = 9;
    EXPECT_EQ(hilorl_runtime_register_plugin(r.rt, &foreign, "foreign"), HLR_ERR_INVALID_ARGUMENT);
    EXPECT_TRUE(has(hilorl_runtime_last_error(r.rt), "plugin in-process:foreign was built for hilorl ABI 9"));

    hilorl_component_info info{};
    info.struct_size = sizeof info;
    ASSERT_EQ(hilorl_runtime_find_component(r.rt, "predicates.host_positive", &info), HLR_OK);
    EXPECT_STREQ(info.file, "in-process:host");

    hilorl_env* env = hilorl_env_create(r.rt, "env.waypoints", nullptr);
    ASSERT_NE(env, nullptr);
    hilorl_predicates* p = hilorl_predicates_create(r.rt, "predicates.host_positive", nullptr, env);
    ASSERT_NE(p, nullptr) << hilorl_runtime_last_error(r.rt);
    ASSERT_EQ(hilorl_predicates_count(p), 1u);
    const char *id = nullptr, *text = nullptr;
    ASSERT_EQ(hilorl_predicates_describe(p, 0, &id, &text), HLR_OK);
    EXPECT_STREQ(id, "x_positive");
    EXPECT_STREQ(text, "x > 0");
    std::vector<double> obs(18, 0.0), out(2);
    obs[0] = 0.5;
    obs[9] = -0.5;
    ASSERT_EQ(hilorl_predicates_evaluate(p, 2, obs.data(), 18, out.data(), 2), HLR_OK);
    EXPECT_EQ(out, (std::vector<double>{1.0, 0.0}));
    EXPECT_EQ(hilorl_predicates_evaluate(p, 2, obs.data(), 17, out.data(), 2), HLR_ERR_INVALID_ARGUMENT);
    EXPECT_TRUE(has(hilorl_predicates_last_error(p), "obs has 17 elements, expected 18"));
    hilorl_predicates_destroy(p);

    // The environment's own hints work through the same call.
    ASSERT_GE(hilorl_env_predicate_hint_count(env), 1u);
    const char *comp = nullptr, *cfg = nullptr;
    ASSERT_EQ(hilorl_env_predicate_hint(env, 0, &comp, &cfg), HLR_OK);
    hilorl_predicates* hinted = hilorl_predicates_create(r.rt, comp, "env-default", env);
    ASSERT_NE(hinted, nullptr) << hilorl_runtime_last_error(r.rt);
    EXPECT_GT(hilorl_predicates_count(hinted), 0u);
    hilorl_predicates_destroy(hinted);
    hilorl_env_destroy(env);
    EXPECT_EQ(g_deinit_calls, 1);
  }
  EXPECT_EQ(g_deinit_calls, 2);  // the registered one when the runtime goes
}

TEST(CApiEnv, TheConformanceKitChecksARegisteredComponentInProcess) {
  Runtime r;
  ASSERT_EQ(hilorl_runtime_register_plugin(r.rt, &kPosPlugin, "host"), HLR_OK) << hilorl_runtime_last_error(r.rt);
  ASSERT_EQ(hilorl_runtime_check_component(r.rt, "predicates.host_positive", "{\"seed\": 3, \"env\": \"env.waypoints\"}"), HLR_OK)
      << hilorl_runtime_last_error(r.rt);
  const std::string report = hilorl_runtime_result_json(r.rt);
  for (const char* check : {"predicates.count", "predicates.describe", "predicates.range", "predicates.batch"})
    EXPECT_TRUE(has(report.c_str(), std::string("\"check\":\"") + check + "\",\"reason\"")) << report;
  EXPECT_TRUE(has(report.c_str(), "\"ok\":true")) << report;
  EXPECT_EQ(hilorl_runtime_check_component(r.rt, "env.waypoints", nullptr), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_runtime_last_error(r.rt), "only predicate generators, policies and planners"));
  EXPECT_EQ(hilorl_runtime_check_component(r.rt, "predicates.host_positive", "{\"sed\": 1}"), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_TRUE(has(hilorl_runtime_last_error(r.rt), "unknown option 'sed'"));
}

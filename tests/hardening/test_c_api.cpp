// The embedding API returns the status of what went wrong and always says why.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "hilorl/hilorl.h"

namespace {

struct Runtime {
  hilorl_runtime* rt = hilorl_runtime_create();
  Runtime() {
    EXPECT_EQ(hilorl_runtime_load_plugin(rt, FAULTY_PLUGIN), HLR_OK) << hilorl_runtime_last_error(rt);
    EXPECT_EQ(hilorl_runtime_load_search_path(rt), HLR_OK) << hilorl_runtime_last_error(rt);
  }
  ~Runtime() { hilorl_runtime_destroy(rt); }
};

}  // namespace

TEST(CApi, APluginsStateAndNumericErrorsKeepTheirStatus) {
  Runtime r;
  hilorl_env* wp = hilorl_env_create(r.rt, "env.waypoints", nullptr);
  ASSERT_NE(wp, nullptr) << hilorl_runtime_last_error(r.rt);
  std::vector<double> obs(hilorl_env_observation_dim(wp)), act(hilorl_env_action_dim(wp), 0.0);
  EXPECT_EQ(hilorl_env_step(wp, act.data(), obs.data(), nullptr, nullptr, nullptr), HLR_ERR_STATE);
  EXPECT_NE(std::string(hilorl_env_last_error(wp)).find("env.waypoints: step failed"), std::string::npos)
      << hilorl_env_last_error(wp);
  hilorl_env_destroy(wp);

  hilorl_env* bad = hilorl_env_create(r.rt, "env.faulty", "{\"fault\": \"nan_obs\", \"at_step\": 1}");
  ASSERT_NE(bad, nullptr) << hilorl_runtime_last_error(r.rt);
  double x = 0, a = 1;
  ASSERT_EQ(hilorl_env_reset(bad, 0, &x), HLR_OK);
  EXPECT_EQ(hilorl_env_step(bad, &a, &x, nullptr, nullptr, nullptr), HLR_ERR_NUMERIC);
  EXPECT_NE(std::string(hilorl_env_last_error(bad)).find("not a finite number"), std::string::npos) << hilorl_env_last_error(bad);
  hilorl_env_destroy(bad);
}

TEST(CApi, NullArgumentsAndBadIndicesSayWhich) {
  Runtime r;
  hilorl_env* env = hilorl_env_create(r.rt, "env.waypoints", "");
  ASSERT_NE(env, nullptr);
  EXPECT_EQ(hilorl_env_reset(env, 0, nullptr), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_STREQ(hilorl_env_last_error(env), "hilorl_env_reset: obs is NULL");
  double obs[16] = {0};
  EXPECT_EQ(hilorl_env_step(env, nullptr, obs, nullptr, nullptr, nullptr), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_STREQ(hilorl_env_last_error(env), "hilorl_env_step: action is NULL");
  hilorl_env_destroy(env);

  hilorl_component_info info{};
  info.struct_size = sizeof info;
  EXPECT_EQ(hilorl_runtime_component(r.rt, 9999, &info), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(hilorl_runtime_last_error(r.rt)).find("index 9999 is out of range"), std::string::npos)
      << hilorl_runtime_last_error(r.rt);
}

TEST(CApi, UnknownFlagBitsAndInvalidConfigValuesAreRefused) {
  Runtime r;
  EXPECT_EQ(hilorl_trainer_create(r.rt, "env.waypoints", nullptr, CURRENT_DIR "/c-api-flags", 0x80u), nullptr);
  EXPECT_NE(std::string(hilorl_runtime_last_error(r.rt)).find("unknown flag bits 0x80"), std::string::npos)
      << hilorl_runtime_last_error(r.rt);
  EXPECT_EQ(hilorl_trainer_create(r.rt, "env.waypoints", "{\"ppo\": {\"gamma\": 7}}", CURRENT_DIR "/c-api-gamma", 0), nullptr);
  EXPECT_NE(std::string(hilorl_runtime_last_error(r.rt)).find("config key 'ppo.gamma' is 7, outside its allowed range [0, 1]"),
            std::string::npos)
      << hilorl_runtime_last_error(r.rt);
}

TEST(CApi, TheSearchPathReportsEachSkippedFileAndLoadsTheRest) {
  setenv("HILORL_PLUGIN_PATH", NO_ENTRY_PLUGIN ":" FAULTY_PLUGIN, 1);
  hilorl_runtime* rt = hilorl_runtime_create();
  EXPECT_EQ(hilorl_runtime_load_search_path(rt), HLR_OK) << hilorl_runtime_last_error(rt);
  unsetenv("HILORL_PLUGIN_PATH");
  ASSERT_EQ(hilorl_runtime_skipped_count(rt), 1u);
  const char *path = nullptr, *reason = nullptr;
  ASSERT_EQ(hilorl_runtime_skipped(rt, 0, &path, &reason), HLR_OK);
  EXPECT_STREQ(path, NO_ENTRY_PLUGIN);
  EXPECT_NE(std::string(reason).find("not a hilorl plugin"), std::string::npos) << reason;
  EXPECT_EQ(hilorl_runtime_skipped(rt, 1, &path, &reason), HLR_ERR_INVALID_ARGUMENT);
  hilorl_env* env = hilorl_env_create(rt, "env.faulty", nullptr);
  EXPECT_NE(env, nullptr) << hilorl_runtime_last_error(rt);
  hilorl_env_destroy(env);
  hilorl_runtime_destroy(rt);
}

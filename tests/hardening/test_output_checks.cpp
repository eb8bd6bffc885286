// The runtime's checks of what plugins return, the search path that skips bad files, and the
// status codes of core errors. The faults come from tests/hardening/plugins/faulty.c, a plain-C
// plugin that no helper library checks first.
#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include "hilorl/core/components.hpp"
#include "hilorl/core/registry.hpp"
#include "hilorl/core/run_config.hpp"

using namespace hilorl;

namespace {

const std::string kFaulty = FAULTY_PLUGIN;

struct Caught {
  std::string what;
  hlr_status status = HLR_OK;
};

Caught caught(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const Error& e) {
    return {e.what(), e.status};
  }
  return {};
}

Registry& faulty_registry() {
  static Registry r = [] {
    Registry reg;
    reg.load_file(kFaulty);
    return reg;
  }();
  return r;
}

// Reset with `seed`, then step right until the episode ends.
void run_episode(Environment& env, uint64_t seed) {
  std::vector<double> obs(env.obs_dim()), act(env.act_dim(), 1.0);
  env.reset(seed, obs.data());
  for (;;) {
    hlr_step_result r = env.step(act.data(), obs.data());
    if (r.terminated || r.truncated) return;
  }
}

Environment faulty_env(const std::string& fault, int at_step = 3) {
  return Environment(*faulty_registry().find("env.faulty"),
                     "{\"fault\": \"" + fault + "\", \"at_step\": " + std::to_string(at_step) + "}", default_host());
}

}  // namespace

TEST(OutputChecks, ANanObservationNamesTheComponentCallEpisodeStepAndFeature) {
  Environment env = faulty_env("nan_obs");
  const Caught c = caught([&] { run_episode(env, 2); });
  EXPECT_EQ(c.status, HLR_ERR_NUMERIC);
  EXPECT_NE(c.what.find("env.faulty: step returned observation[0 (x)] = nan, not a finite number (episode seed 2, step 3)"),
            std::string::npos)
      << c.what;
}

TEST(OutputChecks, AnObservationOutsideItsBoundsIsAnError) {
  Environment env = faulty_env("oob_obs", 4);
  const Caught c = caught([&] { run_episode(env, 0); });
  EXPECT_NE(c.what.find("env.faulty: step returned observation[0 (x)] = 1.5, outside its bounds [0, 1] (episode seed 0, step 4)"),
            std::string::npos)
      << c.what;
}

TEST(OutputChecks, ANanRewardIsAnError) {
  Environment env = faulty_env("nan_reward");
  const Caught c = caught([&] { run_episode(env, 1); });
  EXPECT_EQ(c.status, HLR_ERR_NUMERIC);
  EXPECT_NE(c.what.find("env.faulty: step returned reward nan, not a finite number (episode seed 1, step 3)"), std::string::npos)
      << c.what;
}

TEST(OutputChecks, APredicateOutsideZeroOneIsAnErrorEvenIfThePlannerWouldNotCheck) {
  Environment env = faulty_env("none");
  for (const char* fault : {"above_one", "nan"}) {
    PredicateGenerator gen(*faulty_registry().find("predicates.faulty"), std::string("{\"fault\": \"") + fault + "\"}",
                           default_host(), env.spec().observation);
    std::vector<double> obs(1), out(1);
    env.reset(3, obs.data());
    const Caught c = caught([&] { gen.evaluate(1, obs.data(), out.data()); });
    const std::string value = std::string(fault) == "nan" ? "nan" : "1.5";
    EXPECT_NE(c.what.find("predicates.faulty: evaluate returned predicate 0 (x>0.5) = " + value + ", outside [0, 1] (episode seed 3, step 0)"),
              std::string::npos)
        << c.what;
  }
}

TEST(OutputChecks, APredicateReadingBeyondTheObservationIsRefusedAtStart) {
  Environment env = faulty_env("none");
  const Caught c = caught([&] {
    PredicateGenerator gen(*faulty_registry().find("predicates.faulty"), "{\"fault\": \"bad_source\"}", default_host(),
                           env.spec().observation);
  });
  EXPECT_NE(c.what.find("predicates.faulty: describe returned predicate 0 (x>0.5) reading observation feature 7, beyond the observation's 1"),
            std::string::npos)
      << c.what;
}

TEST(OutputChecks, TurnedOffTheyLetTheFaultThrough) {
  Environment env = faulty_env("oob_obs");
  set_output_checks(false);
  const Caught c = caught([&] { run_episode(env, 0); });
  set_output_checks(true);
  EXPECT_EQ(c.what, "");
  EXPECT_NE(caught([&] { run_episode(env, 0); }).what, "");
}

TEST(SearchPath, ABadFileOrAMissingFolderIsSkippedWithTheReasonAndTheRestLoads) {
  const std::string missing = std::string(CURRENT_DIR) + "/no-such-folder";
  const std::string path = std::string(NO_ENTRY_PLUGIN) + ":" + missing + ":" + kFaulty;
  setenv("HILORL_PLUGIN_PATH", path.c_str(), 1);
  Registry r;
  r.load_search_path();
  unsetenv("HILORL_PLUGIN_PATH");
  EXPECT_NE(r.find("env.faulty"), nullptr);
  EXPECT_NE(r.find("env.waypoints"), nullptr);  // the default plugin folder still loads
  ASSERT_EQ(r.skipped().size(), 2u);
  EXPECT_EQ(r.skipped()[0].path, NO_ENTRY_PLUGIN);
  EXPECT_NE(r.skipped()[0].reason.find("not a hilorl plugin"), std::string::npos) << r.skipped()[0].reason;
  EXPECT_EQ(r.skipped()[1].path, missing);
  EXPECT_NE(r.skipped()[1].reason.find("does not exist"), std::string::npos) << r.skipped()[1].reason;
  // An explicit path stays an error.
  Registry explicit_load;
  EXPECT_NE(caught([&] { explicit_load.load_path(NO_ENTRY_PLUGIN); }).what.find("not a hilorl plugin"), std::string::npos);
}

TEST(Statuses, CoreErrorsCarryTheStatusTheyMapTo) {
  EXPECT_EQ(caught([] { resolve_run_config("", "", {"ppo.lr=-1"}); }).status, HLR_ERR_INVALID_ARGUMENT);
  // A plugin's own status passes through: waypoints refuses a step before reset with HLR_ERR_STATE.
  Registry r;
  r.load_search_path();
  Environment env(r.get("env.waypoints", HLR_KIND_ENV), "", r.host());
  std::vector<double> obs(env.obs_dim()), act(env.act_dim(), 0.0);
  const Caught c = caught([&] { env.step(act.data(), obs.data()); });
  EXPECT_EQ(c.status, HLR_ERR_STATE) << c.what;
}

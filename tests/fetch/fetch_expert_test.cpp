// predicates.fetch_expert: the paper's Eq. 5 on known observations and inside the environment.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "plugin_host.hpp"

using fetch_test::Env;

namespace {

const hilorl::ComponentRecord& expert() {
  return hilorl_test::component(HLR_FETCH_EXPERT_PLUGIN, "predicates.fetch_expert");
}

struct Preds : hilorl_test::Instance<hlr_predicates_api> {
  explicit Preds(const std::string& config = "{}") : Instance(expert(), config) {}
};

// A box with the Fetch names (only the ones Eq. 5 reads plus a decoy), in a shuffled order.
struct Box {
  std::vector<const char*> names = {"decoy", "finger_right", "grip_x", "grip_y", "grip_z",
                                    "object_x", "object_y", "object_z", "finger_left"};
  std::vector<double> lo = std::vector<double>(9, -1e9), hi = std::vector<double>(9, 1e9);
  hlr_box box() { return hlr_box{sizeof(hlr_box), 9, lo.data(), hi.data(), names.data()}; }
};

// obs in Box order: decoy, fr, gx, gy, gz, ox, oy, oz, fl
std::vector<double> obs(double gx, double gy, double gz, double ox, double oy, double oz, double fl, double fr) {
  return {123.0, fr, gx, gy, gz, ox, oy, oz, fl};
}

TEST(FetchExpert, KnownValuesOfEq5) {
  Preds p;
  Box b;
  hlr_box box = b.box();
  ASSERT_EQ(p.api()->bind(p.self(), &box), HLR_OK) << p.last_error();
  ASSERT_EQ(p.api()->count(p.self()), 2u);
  hlr_predicate_info info{};
  ASSERT_EQ(p.api()->describe(p.self(), 0, &info), HLR_OK);
  EXPECT_STREQ(info.id, "fetch_expert.can_grab");
  EXPECT_NE(std::string(info.text).find("|g_left + g_right - 0.1| <= 0.03"), std::string::npos) << info.text;
  ASSERT_EQ(info.source_count, 8u);
  EXPECT_EQ(info.sources[0], 5u);  // object_x
  EXPECT_EQ(info.sources[6], 8u);  // finger_left
  EXPECT_EQ(info.sources[7], 1u);  // finger_right
  ASSERT_EQ(p.api()->describe(p.self(), 1, &info), HLR_OK);
  EXPECT_STREQ(info.id, "fetch_expert.is_holding");

  std::vector<std::vector<double>> rows = {
      obs(1.3, 0.7, 0.43, 1.3, 0.7, 0.43, 0.05, 0.05),       // open around: can grab
      obs(1.3, 0.7, 0.43, 1.3, 0.7, 0.43, 0.025, 0.025),     // closed on a 5 cm cube: holding
      obs(1.3, 0.7, 0.46, 1.3, 0.7, 0.43, 0.05, 0.05),       // 3 cm above: neither
      obs(1.3, 0.7, 0.43, 1.31, 0.71, 0.43, 0.0475, 0.05),   // 0.01 + 0.01 + 0.0025 = 0.0225 <= 0.03
      obs(1.3, 0.7, 0.43, 1.31, 0.71, 0.44, 0.05, 0.05),     // 0.03 + 0.001 gap error: just outside
      obs(1.3, 0.7, 0.43, 1.3, 0.7, 0.43, 0.0, 0.0),         // closed on nothing: neither
  };
  rows[4][8] = 0.049;
  std::vector<double> flat;
  for (auto& r : rows) flat.insert(flat.end(), r.begin(), r.end());
  std::vector<double> out(rows.size() * 2, -1);
  ASSERT_EQ(p.api()->evaluate(p.self(), static_cast<uint32_t>(rows.size()), flat.data(), out.data()), HLR_OK);
  const double expect[][2] = {{1, 0}, {0, 1}, {0, 0}, {1, 0}, {0, 0}, {0, 0}};
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(out[2 * i], expect[i][0]) << "row " << i;
    EXPECT_EQ(out[2 * i + 1], expect[i][1]) << "row " << i;
  }
}

TEST(FetchExpert, ConfiguredThresholdsAndErrors) {
  // The shrunken cube of the fine-tuning experiment: holding means a 3 cm gap.
  Preds p(R"({"predicates": [{"name": "is_holding_small", "t": 0.03, "err": 0.01}]})");
  Box b;
  hlr_box box = b.box();
  ASSERT_EQ(p.api()->bind(p.self(), &box), HLR_OK);
  ASSERT_EQ(p.api()->count(p.self()), 1u);
  auto o = obs(1.3, 0.7, 0.43, 1.302, 0.7, 0.43, 0.015, 0.016);
  double out = -1;
  ASSERT_EQ(p.api()->evaluate(p.self(), 1, o.data(), &out), HLR_OK);
  EXPECT_EQ(out, 1.0);

  const auto failure = [](const char* config) {
    return hilorl_test::create_failure<hlr_predicates_api>(expert(), config).message;
  };
  std::string err = failure(R"({"predicates": [{"name": "x", "t": 0.1, "eps": 1}]})");
  EXPECT_NE(err.find("predicates[0].eps"), std::string::npos) << err;
  err = failure(R"({"predicates": [{"name": "x", "t": 0.1, "err": 0}]})");
  EXPECT_NE(err.find("err"), std::string::npos) << err;
  err = failure(R"({"thresholds": []})");
  EXPECT_NE(err.find("thresholds"), std::string::npos) << err;

  // Binding to a space without the finger features names the missing one.
  Preds q;
  Box nb;
  nb.names[8] = "claw_left";
  hlr_box bad = nb.box();
  EXPECT_EQ(q.api()->bind(q.self(), &bad), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(q.last_error().find("finger_left"), std::string::npos) << q.last_error();
}

TEST(FetchExpert, InsideTheEnvironment) {
  Env env(hilorl_test::component(HLR_FETCH_BULLET_PLUGIN, "env.fetch_bullet"));
  Preds p;
  ASSERT_EQ(p.api()->bind(p.self(), &env.spec().observation), HLR_OK) << p.last_error();
  double out[2];
  // Normal start: neither; grab start: can grab; lift start (grasped): holding.
  const double expect[3][2] = {{0, 0}, {1, 0}, {0, 1}};
  for (uint32_t skill = 0; skill < 3; ++skill) {
    for (uint64_t seed = 0; seed < 5; ++seed) {
      ASSERT_EQ(env.skill_reset(skill, seed), HLR_OK);
      ASSERT_EQ(p.api()->evaluate(p.self(), 1, env.obs.data(), out), HLR_OK);
      EXPECT_EQ(out[0], expect[skill][0]) << "skill " << skill << " seed " << seed;
      EXPECT_EQ(out[1], expect[skill][1]) << "skill " << skill << " seed " << seed;
    }
  }
}

}  // namespace

namespace {

// The default predicates (Table 9) through the generic generator: 64 predicates whose truths
// at known start states are the expected bins.
TEST(FetchDefaultPredicates, ThroughPredicatesInterval) {
  Env env(hilorl_test::component(HLR_FETCH_ODE_PLUGIN, "env.fetch_ode"));
  hilorl_test::Instance<hlr_predicates_api> interval(hilorl_test::component(HLR_PREDICATES_INTERVAL_PLUGIN, "predicates.interval"),
                                                     env.predicate_hint("predicates.interval")->c_str());
  const hlr_predicates_api* api = interval.api();
  void* self = interval.self();
  ASSERT_EQ(api->bind(self, &env.spec().observation), HLR_OK) << interval.last_error();
  const uint32_t n = api->count(self);
  ASSERT_EQ(n, 64u);
  std::vector<double> out(n);
  // Every binned feature lies in exactly one interval; the height and goal pairs are exclusive.
  auto check_partition = [&] {
    for (uint32_t f = 0; f < 5; ++f) {
      double sum = 0;
      for (uint32_t k = 0; k < 12; ++k) sum += out[f * 12 + k];
      EXPECT_EQ(sum, 1.0) << "feature " << f;
    }
    EXPECT_EQ(out[60] + out[61], 1.0);
    EXPECT_EQ(out[62] + out[63], 1.0);
  };
  // Normal start: fingers fully open (0.05 lies in [0.026, 1)); cube below the lift height;
  // not at the goal.
  ASSERT_EQ(env.reset(3), HLR_OK);
  ASSERT_EQ(api->evaluate(self, 1, env.obs.data(), out.data()), HLR_OK);
  check_partition();
  EXPECT_EQ(out[3 * 12 + 11], 1.0);
  EXPECT_EQ(out[4 * 12 + 11], 1.0);
  EXPECT_EQ(out[60], 1.0);
  EXPECT_EQ(out[63], 1.0);
  // At every skill start each of the five binned features is true exactly in the bin that holds
  // its value, computed here from the observation (Table 9's edges).
  const double edges[13] = {0, 0.002, 0.004, 0.006, 0.008, 0.01, 0.012, 0.014, 0.016, 0.018, 0.02, 0.026, 1};
  for (uint32_t skill = 0; skill < 4; ++skill) {
    ASSERT_EQ(env.skill_reset(skill, 3), HLR_OK);
    ASSERT_EQ(api->evaluate(self, 1, env.obs.data(), out.data()), HLR_OK);
    check_partition();
    const auto& o = env.obs;
    const double value[5] = {std::abs(o[0] - o[3]), std::abs(o[1] - o[4]), std::abs(o[2] - o[5]), o[9], o[10]};
    for (int f = 0; f < 5; ++f) {
      int bin = 0;
      while (bin < 11 && value[f] >= edges[bin + 1]) ++bin;
      EXPECT_EQ(out[f * 12 + bin], 1.0) << "skill " << skill << " feature " << f << " value " << value[f];
    }
    EXPECT_EQ(out[61], o[5] >= 0.45 ? 1.0 : 0.0);
  }
  // Reach start: the cube is above the lift height (P61).
  EXPECT_EQ(out[61], 1.0);
}

}  // namespace

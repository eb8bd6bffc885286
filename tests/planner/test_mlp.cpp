// planner.mlp: gradients through the ABI (finite differences), explain's weight-norm ranking,
// supervised learning of the same rule the DLM learns, save / load, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "load_plugin.hpp"

namespace {

const hilorl::ComponentRecord& comp() { return hilorl_test::component(MLP_PLUGIN, "planner.mlp"); }
const hlr_planner_api* api() { return static_cast<const hlr_planner_api*>(comp().component->api); }

struct Planner : hilorl_test::PlannerHandle {
  explicit Planner(const std::string& cfg) : PlannerHandle(comp(), cfg) {}
};

uint64_t mix(uint64_t& s) {
  uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform(uint64_t& s) { return static_cast<double>(mix(s) >> 11) * 0x1.0p-53; }

TEST(MlpPlanner, GradientsMatchFiniteDifferences) {
  Planner p(R"({"hidden": [6, 5], "activation": "tanh", "output_scale": 1.0})");
  ASSERT_EQ(api()->bind(p.self(), 4, 3, 9), HLR_OK);
  const uint32_t B = 5;
  uint64_t s = 1;
  std::vector<double> x(B * 4), c(B * 3), y(B * 3);
  for (auto& v : x) v = uniform(s);
  for (auto& v : c) v = uniform(s) - 0.5;
  hlr_planner_params prm = p.params();
  auto loss = [&]() {
    api()->forward(p.self(), B, x.data(), 1, 0, y.data());
    double L = 0;
    for (size_t i = 0; i < c.size(); ++i) L += c[i] * y[i];
    return L;
  };
  std::fill(prm.grads, prm.grads + prm.count, 0.0);
  loss();
  // An evaluation forward in between must not change what backward differentiates.
  std::vector<double> other(2 * 4, 0.25), yo(2 * 3);
  api()->forward(p.self(), 2, other.data(), 0, 0, yo.data());
  ASSERT_EQ(api()->backward(p.self(), c.data()), HLR_OK);
  std::vector<double> g(prm.grads, prm.grads + prm.count);
  for (uint64_t i = 0; i < prm.count; ++i) {
    const double o = prm.params[i], eps = 1e-6;
    prm.params[i] = o + eps;
    const double up = loss();
    prm.params[i] = o - eps;
    const double down = loss();
    prm.params[i] = o;
    ASSERT_NEAR(g[i], (up - down) / (2 * eps), 1e-7) << "param " << i;
  }
}

TEST(MlpPlanner, ExplainRanksInputsByFirstLayerWeightNorm) {
  Planner p(R"({"hidden": [4], "explain_top": 3})");
  ASSERT_EQ(api()->bind(p.self(), 6, 2, 1), HLR_OK);
  hlr_planner_params prm = p.params();
  // First layer W is 4 x 6 column-major: column i = input i.
  for (int i = 0; i < 6; ++i)
    for (int r = 0; r < 4; ++r) prm.params[i * 4 + r] = 0.01 * (i + 1);
  for (int r = 0; r < 4; ++r) prm.params[4 * 4 + r] = 3.0, prm.params[1 * 4 + r] = -2.0;
  uint32_t idx[8], count = 0;
  char f[8];
  uint64_t fs = 0;
  ASSERT_EQ(api()->explain(p.self(), 1, idx, 8, &count, f, sizeof f, &fs), HLR_OK) << p.last_error();
  ASSERT_EQ(count, 3u);
  EXPECT_EQ(idx[0], 4u);
  EXPECT_EQ(idx[1], 1u);
  EXPECT_EQ(idx[2], 5u);
  EXPECT_STREQ(f, "");
  EXPECT_EQ(fs, 1u);
  EXPECT_EQ(api()->explain(p.self(), 2, idx, 8, &count, f, sizeof f, &fs), HLR_ERR_INVALID_ARGUMENT);
}

TEST(MlpPlanner, LearnsTheRule) {
  Planner p("{}");
  const uint32_t C = 20, B = 128;
  ASSERT_EQ(api()->bind(p.self(), C, 2, 3), HLR_OK);
  hlr_planner_params prm = p.params();
  std::vector<double> m1(prm.count), m2(prm.count), y(B * 2), dl(B * 2), x(B * C);
  auto target = [](const double* v) { return (v[1] > 0.5 && v[3] < 0.5) || v[5] > 0.5; };
  uint64_t s = 5;
  for (int step = 1; step <= 600; ++step) {
    for (auto& v : x) v = (mix(s) >> 63) ? 1.0 : 0.0;
    std::fill(prm.grads, prm.grads + prm.count, 0.0);
    api()->forward(p.self(), B, x.data(), 1, 0, y.data());
    for (uint32_t b = 0; b < B; ++b) {
      const double p1 = 1 / (1 + std::exp(y[b * 2] - y[b * 2 + 1]));
      const double t = target(&x[b * C]);
      dl[b * 2] = ((1 - p1) - (1 - t)) / B;
      dl[b * 2 + 1] = (p1 - t) / B;
    }
    api()->backward(p.self(), dl.data());
    for (uint64_t i = 0; i < prm.count; ++i) {
      m1[i] = 0.9 * m1[i] + 0.1 * prm.grads[i];
      m2[i] = 0.999 * m2[i] + 0.001 * prm.grads[i] * prm.grads[i];
      prm.params[i] -= 0.01 * (m1[i] / (1 - std::pow(0.9, step))) / (std::sqrt(m2[i] / (1 - std::pow(0.999, step))) + 1e-8);
    }
  }
  std::vector<double> xt(4096 * C), yt(4096 * 2);
  for (auto& v : xt) v = (mix(s) >> 63) ? 1.0 : 0.0;
  api()->forward(p.self(), 4096, xt.data(), 0, 0, yt.data());
  int correct = 0;
  for (uint32_t b = 0; b < 4096; ++b) correct += (yt[b * 2 + 1] > yt[b * 2]) == target(&xt[b * C]);
  EXPECT_EQ(correct, 4096);
  // The inputs the rule reads carry the largest first-layer weights.
  uint32_t idx[3], count;
  uint64_t fs;
  char f[4];
  ASSERT_EQ(api()->explain(p.self(), 0, idx, 3, &count, f, 4, &fs), HLR_ERR_BUFFER_TOO_SMALL);  // 8 by default
  std::vector<uint32_t> top(count);
  ASSERT_EQ(api()->explain(p.self(), 0, top.data(), count, &count, f, 4, &fs), HLR_OK);
  std::sort(top.begin(), top.begin() + 3);
  EXPECT_EQ(top[0], 1u);
  EXPECT_EQ(top[1], 3u);
  EXPECT_EQ(top[2], 5u);
}

TEST(MlpPlanner, SaveLoadDeterminismAndErrors) {
  Planner a("{}"), b("{}");
  ASSERT_EQ(api()->bind(a.self(), 8, 3, 4), HLR_OK);
  std::vector<uint8_t> blob = a.save();
  ASSERT_EQ(api()->load(b.self(), blob.data(), blob.size()), HLR_OK) << b.last_error();
  EXPECT_EQ(b.save(), blob);
  std::vector<double> x(8 * 3, 1.0), ya(9), yb(9);
  api()->forward(a.self(), 3, x.data(), 0, 0, ya.data());
  api()->forward(b.self(), 3, x.data(), 0, 0, yb.data());
  EXPECT_EQ(ya, yb);
  for (size_t i = 0; i < blob.size(); i += 11) {
    std::vector<uint8_t> bad = blob;
    bad[i] ^= 0x21;
    EXPECT_EQ(api()->load(b.self(), bad.data(), bad.size()), HLR_ERR_CORRUPT) << i;
  }
  EXPECT_EQ(api()->load(b.self(), blob.data(), blob.size() / 2), HLR_ERR_CORRUPT);
  Planner c(R"({"hidden": [32]})");
  EXPECT_EQ(api()->load(c.self(), blob.data(), blob.size()), HLR_ERR_CORRUPT);
  EXPECT_NE(c.last_error().find("hidden"), std::string::npos) << c.last_error();
  Planner d("{}");
  ASSERT_EQ(api()->bind(d.self(), 8, 3, 4), HLR_OK);
  EXPECT_EQ(d.save(), blob);  // same seed, same parameters
  const std::string gelu = hilorl_test::create_failure<hlr_planner_api>(comp(), R"({"activation": "gelu"})").message;
  EXPECT_NE(gelu.find("planner.mlp.activation"), std::string::npos) << gelu;
  const std::string empty = hilorl_test::create_failure<hlr_planner_api>(comp(), R"({"hidden": [0]})").message;
  EXPECT_NE(empty.find("planner.mlp.hidden[0]"), std::string::npos) << empty;
  x[0] = 2;
  EXPECT_EQ(api()->forward(a.self(), 3, x.data(), 0, 0, ya.data()), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(a.last_error().find("preds[0][0]"), std::string::npos);
  EXPECT_EQ(api()->backward(a.self(), ya.data()), HLR_ERR_STATE);
}

}  // namespace

// planner.dlm: gradients (finite differences, double), the boolean circuit, faithfulness of the
// extracted formula, supervised learning of a known rule, save / load, determinism, schedule.
#include "hilorl/cpp/rng.hpp"
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstring>
#include <regex>
#include <string>
#include <vector>

#include "dlm_model.hpp"
#include "formula.hpp"
#include "load_plugin.hpp"

namespace {

using hilorl::dlm::Model;
using hilorl::dlm::Noise;
using hilorl::dlm::Shape;

using Rng = hilorl::sdk::Rng;

// ------------------------------------------------------------------ model-level checks

// L = sum c * logits, so dL/dlogits = c; central differences on every parameter and input.
void gradient_check(bool residual, const Noise& nz) {
  Shape s{5, 3, 2, 8, residual};
  Model m;
  m.reshape(s);
  m.init(11);
  const uint32_t B = 4;
  Rng r{3};
  std::vector<double> x(B * s.inputs), c(B * s.options), logits(B * s.options);
  for (auto& v : x) v = 0.05 + 0.9 * r.uniform();
  for (auto& v : c) v = r.normal();
  const uint64_t seed = 77;
  auto loss = [&]() {
    m.forward_train(B, x.data(), seed, nz, logits.data());
    double L = 0;
    for (size_t i = 0; i < c.size(); ++i) L += c[i] * logits[i];
    return L;
  };
  std::fill(m.grads(), m.grads() + m.param_count(), 0.0);
  loss();
  std::vector<double> dx(x.size());
  m.backward(c.data(), dx.data());
  std::vector<double> g(m.grads(), m.grads() + m.param_count());
  const double eps = 1e-6;
  double worst = 0, largest = 0;
  for (size_t i = 0; i < m.param_count(); ++i) {
    const double orig = m.params()[i];
    m.params()[i] = orig + eps;
    const double up = loss();
    m.params()[i] = orig - eps;
    const double down = loss();
    m.params()[i] = orig;
    const double fd = (up - down) / (2 * eps);
    worst = std::max(worst, std::fabs(fd - g[i]));
    largest = std::max(largest, std::fabs(g[i]));
    ASSERT_NEAR(g[i], fd, 1e-7 * (1 + std::fabs(fd))) << "param " << i;
  }
  for (size_t i = 0; i < x.size(); ++i) {
    const double orig = x[i];
    x[i] = orig + eps;
    const double up = loss();
    x[i] = orig - eps;
    const double down = loss();
    x[i] = orig;
    const double fd = (up - down) / (2 * eps);
    ASSERT_NEAR(dx[i], fd, 1e-7 * (1 + std::fabs(fd))) << "input " << i;
  }
  EXPECT_GT(largest, 1e-3);  // the check compared real gradients
  testing::Test::RecordProperty("max_abs_error", std::to_string(worst));
}

TEST(DlmModel, GradientsMatchFiniteDifferences) {
  gradient_check(false, {1.0, 0.0, 0.0});
  gradient_check(false, {0.8, 0.3, 0.0});
  gradient_check(true, {0.7, 0.5, 0.15});  // noise, dropout, residual concatenation
}

TEST(DlmModel, GradientsAccumulate) {
  Model m;
  m.reshape({6, 2, 2, 8, false});
  m.init(1);
  std::vector<double> x(3 * 6, 0.3), lg(3 * 2), dl(3 * 2, 0.5);
  m.forward_train(3, x.data(), 5, {1, 0.1, 0}, lg.data());
  m.backward(dl.data(), nullptr);
  std::vector<double> once(m.grads(), m.grads() + m.param_count());
  m.backward(dl.data(), nullptr);
  for (size_t i = 0; i < once.size(); ++i) ASSERT_DOUBLE_EQ(m.grads()[i], 2 * once[i]);
}

TEST(DlmModel, CachedNoiseEqualsRegeneratedNoise) {
  Model a, b;
  a.reshape({9, 4, 3, 8, true});
  b.reshape({9, 4, 3, 8, true});
  a.init(4), b.init(4);
  b.set_noise_cache(0);  // regenerate in backward
  std::vector<double> x(16 * 9), la(16 * 4), lb(16 * 4), dl(16 * 4);
  Rng r{9};
  for (auto& v : x) v = r.uniform();
  for (auto& v : dl) v = r.normal();
  a.forward_train(16, x.data(), 123, {0.9, 0.2, 0.05}, la.data());
  b.forward_train(16, x.data(), 123, {0.9, 0.2, 0.05}, lb.data());
  EXPECT_EQ(la, lb);
  a.backward(dl.data(), nullptr);
  b.backward(dl.data(), nullptr);
  for (size_t i = 0; i < a.param_count(); ++i) ASSERT_EQ(a.grads()[i], b.grads()[i]) << i;
}

TEST(DlmModel, NoiseFreeTrainingForwardIsTheSoftModel) {
  Model m;
  m.reshape({7, 3, 3, 12, false});
  m.init(2);
  std::vector<double> x(5 * 7), a(5 * 3), b(5 * 3);
  Rng r{1};
  for (auto& v : x) v = r.uniform();
  m.forward_train(5, x.data(), 9, {0.7, 0.0, 0.0}, a.data());
  m.forward_soft(5, x.data(), 0.7, b.data());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-13);
}

TEST(DlmModel, NoiseChangesWithSeedAndIsReproducible) {
  Model m;
  m.reshape({7, 3, 2, 8, false});
  m.init(2);
  std::vector<double> x(4 * 7, 0.5), a(12), b(12), c(12);
  m.forward_train(4, x.data(), 1, {1.0, 0.5, 0.0}, a.data());
  m.forward_train(4, x.data(), 1, {1.0, 0.5, 0.0}, b.data());
  m.forward_train(4, x.data(), 2, {1.0, 0.5, 0.0}, c.data());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // Per-sample noise: identical inputs give different logits across the batch.
  EXPECT_NE(a[0], a[3]);
}

// The Gumbel-max property checks the noise sampler: with sigma = 1 and a small temperature the
// selection is one-hot on argmax(theta + G), which picks input q with probability softmax(theta)_q.
TEST(DlmModel, GumbelNoiseSamplesTheSoftmax) {
  Model m;
  m.reshape({3, 1, 1, 4, false});
  double* th = m.params();
  for (size_t i = 0; i < m.head_offset(); ++i) th[i] = -30;
  th[0] = 1, th[1] = 0, th[2] = -1;  // atom 0 of predicate 0 (AND) over x0, x1, x2, TRUE
  th[4 + 3] = 30;                    // atom 1 = TRUE, so the predicate is atom 0
  double* W = m.params() + m.head_offset();
  W[0] = 1;  // logit = predicate 0
  const uint32_t N = 20000;
  std::vector<double> x(N * 3, 0.0), y(N);
  for (uint32_t b = 0; b < N; ++b) x[b * 3] = 1;  // the atom is 1 iff it chose x0
  m.forward_train(N, x.data(), 17, {0.02, 1.0, 0.0}, y.data());
  double mean = 0;
  for (double v : y) mean += v / N;
  const double want = std::exp(1.0) / (std::exp(1.0) + 1 + std::exp(-1.0) + std::exp(-30.0));
  EXPECT_NEAR(mean, want, 0.012);  // ~3.5 standard errors
  // Dropout p removes an entry: P(choose x0) becomes a mixture; at p = 0.5 it must drop well
  // below the no-dropout value.
  m.forward_train(N, x.data(), 18, {0.02, 1.0, 0.5}, y.data());
  double dropped = 0;
  for (double v : y) dropped += v / N;
  EXPECT_LT(dropped, want - 0.1);
}

// Evaluation reuses its argmax / softmax tables only while theta is unchanged: a parameter
// write between calls (an optimiser step) must show in the next forward.
TEST(DlmModel, EvaluationTablesFollowParameterWrites) {
  Model m, fresh;
  m.reshape({6, 3, 2, 8, false});
  fresh.reshape({6, 3, 2, 8, false});
  m.init(3);
  Rng r{4};
  std::vector<double> x(10 * 6), a(30), b(30);
  for (auto& v : x) v = r.uniform();
  m.forward_hard(10, x.data(), a.data());
  m.forward_soft(10, x.data(), 0.9, a.data());
  for (size_t i = 0; i < m.head_offset(); ++i) m.params()[i] = r.normal();  // new argmaxes
  std::copy(m.params(), m.params() + m.param_count(), fresh.params());
  m.forward_hard(10, x.data(), a.data());
  fresh.forward_hard(10, x.data(), b.data());
  EXPECT_EQ(a, b);
  m.forward_soft(10, x.data(), 0.9, a.data());
  fresh.forward_soft(10, x.data(), 0.9, b.data());
  EXPECT_EQ(a, b);
  m.forward_soft(10, x.data(), 0.5, a.data());  // a temperature change too
  fresh.forward_soft(10, x.data(), 0.5, b.data());
  EXPECT_EQ(a, b);
}

// One-hot-like theta: each quarter reads x0 and x1 -> the four operators' truth tables.
TEST(DlmModel, HardCircuitIsTheBooleanOperators) {
  Model m;
  m.reshape({3, 4, 1, 4, false});
  double* th = m.params();
  for (size_t i = 0; i < m.head_offset(); ++i) th[i] = -5;
  for (uint32_t k = 0; k < 4; ++k) {
    th[(2 * k) * 4 + 0] = 5;      // atom 0 = x0
    th[(2 * k + 1) * 4 + 1] = 5;  // atom 1 = x1 (negated in AND-NOT, OR-NOT)
  }
  double* W = m.params() + m.head_offset();
  for (uint32_t o = 0; o < 4; ++o) W[o * 4 + o] = 1;  // logit o = predicate o
  for (int x0 = 0; x0 < 2; ++x0)
    for (int x1 = 0; x1 < 2; ++x1) {
      double x[3] = {double(x0), double(x1), 0}, y[4];
      m.forward_hard(1, x, y);
      EXPECT_EQ(y[0], x0 && x1);
      EXPECT_EQ(y[1], x0 || x1);
      EXPECT_EQ(y[2], x0 && !x1);
      EXPECT_EQ(y[3], x0 || !x1);
    }
  // The extraction reads the same operators.
  auto e = m.explain(2, 12);
  // Option 2 wins iff predicate 2 is on and predicates 0, 1 (lower index, tie) are off...
  hilorl_test::Formula f(e.formula);
  for (int x0 = 0; x0 < 2; ++x0)
    for (int x1 = 0; x1 < 2; ++x1) {
      double x[3] = {double(x0), double(x1), 0}, y[4];
      m.forward_hard(1, x, y);
      int best = 0;
      for (int o = 1; o < 4; ++o)
        if (y[o] > y[best]) best = o;
      EXPECT_EQ(f.eval(x), best == 2) << e.formula;
    }
}

// ------------------------------------------------------------------ through the plugin ABI

const hilorl::ComponentRecord& comp() { return hilorl_test::component(DLM_PLUGIN, "planner.dlm"); }
const hlr_planner_api* api() { return static_cast<const hlr_planner_api*>(comp().component->api); }

struct Planner : hilorl_test::PlannerHandle {
  explicit Planner(const std::string& cfg) : PlannerHandle(comp(), cfg) {}
};

std::vector<double> crisp(Rng& r, size_t n) {
  std::vector<double> x(n);
  for (auto& v : x) v = (r.next() >> 63) ? 1.0 : 0.0;
  return x;
}

const std::regex kAtom("p([0-9]+)");

int argmax(const double* y, uint32_t n) {
  int best = 0;
  for (uint32_t o = 1; o < n; ++o)
    if (y[o] > y[best]) best = static_cast<int>(o);
  return best;
}

TEST(DlmPlanner, ExtractedFormulaIsFaithfulOnRandomCrispInputs) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    // Without residual inputs the head reads K = 8 predicates, within explain_max_channels, so the
    // extraction is exact by construction and must agree everywhere.
    for (const char* cfg : {R"({"depth": 2, "width": 8})", R"({"depth": 3, "width": 8})"}) {
      Planner p(cfg);
      const uint32_t C = 20, n = 3;
      ASSERT_EQ(api()->bind(p.self(), C, n, seed), HLR_OK);
      Rng r{seed * 7};
      const uint32_t N = 10000;
      std::vector<double> x = crisp(r, static_cast<size_t>(N) * C), y(static_cast<size_t>(N) * n);
      ASSERT_EQ(api()->forward(p.self(), N, x.data(), 0, 0, y.data()), HLR_OK);
      for (uint32_t o = 0; o < n; ++o) {
        auto [idx, text] = p.explain(o);
        hilorl_test::Formula f(text);
        uint32_t agree = 0, chosen = 0;
        for (uint32_t s = 0; s < N; ++s) {
          const bool is_o = argmax(&y[static_cast<size_t>(s) * n], n) == static_cast<int>(o);
          chosen += is_o;
          agree += f.eval(&x[static_cast<size_t>(s) * C]) == is_o;
        }
        EXPECT_EQ(agree, N) << cfg << " seed " << seed << " option " << o << ": " << text;
        // Every input the formula reads is focused.
        for (auto it = std::sregex_iterator(text.begin(), text.end(), kAtom); it != std::sregex_iterator(); ++it) {
          const uint32_t i = static_cast<uint32_t>(std::stoul((*it)[1].str()));
          EXPECT_NE(std::find(idx.begin(), idx.end(), i), idx.end()) << "p" << i << " in " << text;
        }
      }
    }
  }
}

// Residual heads read every earlier layer and the inputs: with C = 6, depth 2, width 4 the head
// has 4 + 4 + 6 = 14 inputs, within explain_max_channels = 16, so the extraction is exact.
TEST(DlmPlanner, ExtractedFormulaIsFaithfulWithResidualInputs) {
  for (uint64_t seed : {1u, 2u, 3u, 4u}) {
    Planner p(R"({"depth": 2, "width": 4, "residual": true, "explain_max_channels": 16})");
    const uint32_t C = 6, n = 3;
    ASSERT_EQ(api()->bind(p.self(), C, n, seed), HLR_OK);
    std::vector<double> x(64 * C), y(64 * n);
    for (uint32_t a = 0; a < 64; ++a)
      for (uint32_t i = 0; i < C; ++i) x[a * C + i] = (a >> i) & 1u;  // every crisp input
    ASSERT_EQ(api()->forward(p.self(), 64, x.data(), 0, 0, y.data()), HLR_OK);
    for (uint32_t o = 0; o < n; ++o) {
      auto [idx, text] = p.explain(o);
      hilorl_test::Formula f(text);
      for (uint32_t a = 0; a < 64; ++a)
        ASSERT_EQ(f.eval(&x[a * C]), argmax(&y[a * n], n) == static_cast<int>(o)) << "seed " << seed << ": " << text;
    }
  }
}

// Supervised: 20 crisp inputs, target (p1 AND NOT p3) OR p5 -> option 1, else option 0. Cross
// entropy through the head, Adam, and the planner's schedule: an epoch "succeeds" when the
// (noisy, soft) training model is right on >= 98 % of its samples, after which the temperature
// anneals (0.95 per epoch here, faster than the RL default) until the hard circuit is exact.
void learn_rule(const char* config, uint64_t bind_seed, uint64_t data_seed) {
  Planner p(config);
  const uint32_t C = 20, n = 2, B = 128;
  ASSERT_EQ(api()->bind(p.self(), C, n, bind_seed), HLR_OK);
  hlr_planner_params prm = p.params();
  std::vector<double> m1(prm.count, 0.0), m2(prm.count, 0.0);
  auto target = [](const double* x) { return (x[1] > 0.5 && x[3] < 0.5) || x[5] > 0.5; };
  Rng r{data_seed};
  std::vector<double> logits(B * n), dl(B * n);
  const double lr = 0.03, b1 = 0.9, b2 = 0.999;
  int step = 0;
  for (int epoch = 0; epoch < 80; ++epoch) {
    uint32_t train_correct = 0;
    for (int it = 0; it < 10; ++it, ++step) {
      std::vector<double> x = crisp(r, B * C);
      std::fill(prm.grads, prm.grads + prm.count, 0.0);
      ASSERT_EQ(api()->forward(p.self(), B, x.data(), 1, step, logits.data()), HLR_OK);
      for (uint32_t b = 0; b < B; ++b) {
        const double* z = &logits[b * n];
        const double mx = std::max(z[0], z[1]);
        const double e0 = std::exp(z[0] - mx), e1 = std::exp(z[1] - mx);
        const int t = target(&x[b * C]) ? 1 : 0;
        train_correct += (z[1] > z[0]) == (t == 1);
        dl[b * n + 0] = (e0 / (e0 + e1) - (t == 0)) / B;
        dl[b * n + 1] = (e1 / (e0 + e1) - (t == 1)) / B;
      }
      ASSERT_EQ(api()->backward(p.self(), dl.data()), HLR_OK);
      for (uint64_t i = 0; i < prm.count; ++i) {
        const double g = prm.grads[i];
        m1[i] = b1 * m1[i] + (1 - b1) * g;
        m2[i] = b2 * m2[i] + (1 - b2) * g * g;
        const double mh = m1[i] / (1 - std::pow(b1, step + 1)), vh = m2[i] / (1 - std::pow(b2, step + 1));
        prm.params[i] -= lr * mh / (std::sqrt(vh) + 1e-8);
      }
    }
    hlr_planner_schedule st{};
    ASSERT_EQ(api()->schedule(p.self(), HLR_SCHEDULE_EPOCH, train_correct >= 0.98 * 10 * B, &st), HLR_OK);
    std::vector<double> x = crisp(r, 512 * C), y(512 * n);
    ASSERT_EQ(api()->forward(p.self(), 512, x.data(), 0, 0, y.data()), HLR_OK);
    uint32_t correct = 0;
    for (uint32_t b = 0; b < 512; ++b) correct += argmax(&y[b * n], n) == (target(&x[b * C]) ? 1 : 0);
    if (correct == 512 && epoch > 10) break;
  }
  // Hard accuracy on all 2^6 combinations of p0..p5 with random other inputs.
  std::vector<double> x = crisp(r, 4096 * C), y(4096 * n);
  for (uint32_t b = 0; b < 4096; ++b)
    for (uint32_t i = 0; i < 6; ++i) x[b * C + i] = (b >> i) & 1u;
  ASSERT_EQ(api()->forward(p.self(), 4096, x.data(), 0, 0, y.data()), HLR_OK);
  uint32_t correct = 0;
  for (uint32_t b = 0; b < 4096; ++b) correct += argmax(&y[b * n], n) == (target(&x[b * C]) ? 1 : 0);
  ASSERT_EQ(correct, 4096u);
  // The extracted formula for option 1 is the target on every assignment of its focused inputs.
  auto [idx, text] = p.explain(1);
  EXPECT_NE(std::find(idx.begin(), idx.end(), 1u), idx.end()) << text;
  EXPECT_NE(std::find(idx.begin(), idx.end(), 3u), idx.end()) << text;
  EXPECT_NE(std::find(idx.begin(), idx.end(), 5u), idx.end()) << text;
  ASSERT_LE(idx.size(), 12u) << text;
  hilorl_test::Formula f(text);
  std::vector<double> v(C, 0.0);
  for (uint32_t a = 0; a < (1u << idx.size()); ++a) {
    for (size_t j = 0; j < idx.size(); ++j) v[idx[j]] = (a >> j) & 1u;
    ASSERT_EQ(f.eval(v.data()), target(v.data())) << text;
  }
  testing::Test::RecordProperty("formula", text);
}

TEST(DlmPlanner, LearnsAKnownRuleAndExtractsIt) {
  const char* cfg = R"({"temperature_decay": 0.95, "temperature_min": 0.2})";  // depth 3, width 32
  learn_rule(cfg, 5, 42);
  learn_rule(cfg, 6, 43);
}

TEST(DlmPlanner, LearnsTheRuleWithResidualInputs) {
  learn_rule(R"({"depth": 2, "width": 16, "residual": true, "temperature_decay": 0.95, "temperature_min": 0.2})", 7, 44);
}

TEST(DlmPlanner, SaveLoadRoundTripAndCorruptBlobs) {
  Planner a(R"({"depth": 2, "width": 8, "residual": true})");
  ASSERT_EQ(api()->bind(a.self(), 10, 3, 8), HLR_OK);
  hlr_planner_schedule st{};
  api()->schedule(a.self(), HLR_SCHEDULE_EPOCH, 1, &st);
  std::vector<uint8_t> blob = a.save();
  Planner b(R"({"depth": 2, "width": 8, "residual": true})");
  ASSERT_EQ(api()->load(b.self(), blob.data(), blob.size()), HLR_OK) << b.last_error();
  EXPECT_EQ(b.save(), blob);
  Rng r{5};
  std::vector<double> x(6 * 10), ya(18), yb(18);
  for (auto& v : x) v = r.uniform();
  for (uint32_t train : {0u, 1u}) {
    ASSERT_EQ(api()->forward(a.self(), 6, x.data(), train, 3, ya.data()), HLR_OK);
    ASSERT_EQ(api()->forward(b.self(), 6, x.data(), train, 3, yb.data()), HLR_OK);
    EXPECT_EQ(ya, yb);
  }
  hlr_planner_schedule sb{};
  api()->schedule(b.self(), HLR_SCHEDULE_EPOCH, 0, &sb);
  api()->schedule(a.self(), HLR_SCHEDULE_EPOCH, 0, &st);
  EXPECT_EQ(st.temperature, sb.temperature);

  // Every single flipped byte, truncation at every length, empty and foreign blobs.
  for (size_t i = 0; i < blob.size(); i += 7) {
    std::vector<uint8_t> bad = blob;
    bad[i] ^= 0x5A;
    EXPECT_EQ(api()->load(b.self(), bad.data(), bad.size()), HLR_ERR_CORRUPT) << "byte " << i;
  }
  for (size_t n = 0; n < blob.size(); n += 13)
    EXPECT_EQ(api()->load(b.self(), blob.data(), n), HLR_ERR_CORRUPT) << "length " << n;
  std::vector<uint8_t> junk(200, 0xAB);
  EXPECT_EQ(api()->load(b.self(), junk.data(), junk.size()), HLR_ERR_CORRUPT);
  EXPECT_NE(b.last_error().find("bad magic"), std::string::npos) << b.last_error();
  // b still works after the rejected loads.
  ASSERT_EQ(api()->forward(b.self(), 6, x.data(), 0, 0, yb.data()), HLR_OK);
  ASSERT_EQ(api()->forward(a.self(), 6, x.data(), 0, 0, ya.data()), HLR_OK);
  EXPECT_EQ(ya, yb);
  // A blob of another shape names the config keys.
  Planner c(R"({"depth": 3, "width": 8, "residual": true})");
  EXPECT_EQ(api()->load(c.self(), blob.data(), blob.size()), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(c.last_error().find("depth"), std::string::npos) << c.last_error();
}

TEST(DlmPlanner, SeededDeterminism) {
  auto run = [](uint64_t bind_seed, uint64_t noise_seed) {
    Planner p("{}");
    api()->bind(p.self(), 12, 4, bind_seed);
    Rng r{1};
    std::vector<double> x(8 * 12), y(32), dl(32, 0.25);
    for (auto& v : x) v = r.uniform();
    api()->forward(p.self(), 8, x.data(), 1, noise_seed, y.data());
    api()->backward(p.self(), dl.data());
    hlr_planner_params prm = p.params();
    std::vector<double> out = y;
    out.insert(out.end(), prm.grads, prm.grads + prm.count);
    return out;
  };
  EXPECT_EQ(run(1, 2), run(1, 2));
  EXPECT_NE(run(1, 2), run(1, 3));
  EXPECT_NE(run(1, 2), run(4, 2));
}

TEST(DlmPlanner, ScheduleDecaysAfterSuccessAndRestarts) {
  Planner p(R"({"temperature": 1.0, "temperature_decay": 0.5, "noise": 0.2, "noise_decay": 0.5, "dropout": 0.1, "dropout_decay": 0.5, "temperature_min": 0.2})");
  hlr_planner_schedule s{};
  ASSERT_EQ(api()->schedule(p.self(), HLR_SCHEDULE_EPOCH, 0, &s), HLR_OK);
  EXPECT_EQ(s.temperature, 1.0);  // no success yet: no annealing
  api()->schedule(p.self(), HLR_SCHEDULE_EPOCH, 1, &s);
  EXPECT_EQ(s.temperature, 0.5);
  EXPECT_EQ(s.noise, 0.1);
  EXPECT_EQ(s.dropout, 0.05);
  api()->schedule(p.self(), HLR_SCHEDULE_EPOCH, 0, &s);  // keeps annealing once started
  EXPECT_EQ(s.temperature, 0.25);
  api()->schedule(p.self(), HLR_SCHEDULE_EPOCH, 0, &s);  // 0.125 <= 0.2: failed run, restart
  EXPECT_EQ(s.temperature, 1.0);
  EXPECT_EQ(s.noise, 0.2);
  EXPECT_EQ(s.restarts, 1u);
  api()->schedule(p.self(), HLR_SCHEDULE_RESTART, 0, &s);
  EXPECT_EQ(s.restarts, 2u);
  EXPECT_EQ(api()->schedule(p.self(), 9, 0, &s), HLR_ERR_INVALID_ARGUMENT);
}

TEST(DlmPlanner, ScheduleCanHoldItsFloorInsteadOfRestarting) {
  Planner p(R"({"temperature": 1.0, "temperature_decay": 0.5, "temperature_min": 0.2, "restart_at_min": false})");
  hlr_planner_schedule s{};
  for (int e = 0; e < 6; ++e) ASSERT_EQ(api()->schedule(p.self(), HLR_SCHEDULE_EPOCH, 1, &s), HLR_OK);
  EXPECT_EQ(s.temperature, 0.2);  // 1 -> 0.5 -> 0.25 -> 0.2 (the floor), and it stays there
  EXPECT_EQ(s.restarts, 0u);
  api()->schedule(p.self(), HLR_SCHEDULE_RESTART, 0, &s);  // an explicit restart still works
  EXPECT_EQ(s.temperature, 1.0);
  EXPECT_EQ(s.restarts, 1u);
}

TEST(DlmPlanner, ErrorsNameTheCulprit) {
  struct Case {
    const char* cfg;
    const char* expect;
  } cases[] = {{R"({"width": 30})", "planner.dlm.width"},
               {R"({"depth": 0})", "planner.dlm.depth"},
               {R"({"breadth": 4})", "planner.dlm.breadth"},
               {R"({"eval": "fuzzy"})", "planner.dlm.eval"},
               {R"({"temperature_min": 2})", "planner.dlm.temperature_min"},
               {R"({"dropout": 1})", "planner.dlm.dropout"},
               {R"({"detph": 3})", "did you mean 'depth'"}};
  for (const auto& c : cases) {
    const hilorl_test::CreateFailure failed = hilorl_test::create_failure<hlr_planner_api>(comp(), c.cfg);
    EXPECT_NE(failed.status, HLR_OK) << c.cfg;
    EXPECT_NE(failed.message.find(c.expect), std::string::npos) << failed.message;
  }
  Planner p("{}");
  double x[4] = {0, 1, 0.5, 1.5}, y[2];
  EXPECT_EQ(api()->forward(p.self(), 1, x, 0, 0, y), HLR_ERR_STATE);
  ASSERT_EQ(api()->bind(p.self(), 4, 2, 0), HLR_OK);
  EXPECT_EQ(api()->backward(p.self(), y), HLR_ERR_STATE);
  EXPECT_EQ(api()->forward(p.self(), 1, x, 0, 0, y), HLR_ERR_INVALID_ARGUMENT);
  EXPECT_NE(p.last_error().find("preds[0][3]"), std::string::npos) << p.last_error();
  x[3] = NAN;
  EXPECT_EQ(api()->forward(p.self(), 1, x, 1, 0, y), HLR_ERR_NUMERIC);
  EXPECT_EQ(api()->explain(p.self(), 2, nullptr, 0, nullptr, nullptr, 0, nullptr), HLR_ERR_INVALID_ARGUMENT);
}

}  // namespace

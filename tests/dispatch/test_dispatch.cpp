// The CPU-specific kernels against the baseline ones, on random inputs, for every target this
// CPU runs (the others are skipped and say so). FMA and a different order of the sums change
// the rounding, so results agree within the stated tolerances, not bit for bit; comparisons
// and selections (ReLU masks, argmax, lanes) agree exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "dlm_kernels.hpp"
#include "hilorl/cpu/dispatch.hpp"
#include "hilorl/nn/nn.hpp"
#include "kernels.hpp"
#include "kinematics.hpp"

namespace {

using hilorl::cpu::Target;
namespace nn = hilorl::nn;
namespace dlm = hilorl::dlm;

// |a - b| <= tol (1 + |b|), elementwise.
template <class A, class B>
void expect_near_all(const A& a, const B& b, double tol, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  size_t bad = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double x = static_cast<double>(a[i]), y = static_cast<double>(b[i]);
    if (!(std::fabs(x - y) <= tol * (1 + std::fabs(y))) && bad++ < 5)
      ADD_FAILURE() << what << "[" << i << "]: " << x << " vs baseline " << y << " (tolerance " << tol << ")";
  }
}

template <class S>
nn::AlignedVector<S> random(size_t n, nn::Rng& rng, double lo = -1, double hi = 1) {
  nn::AlignedVector<S> v(n);
  for (auto& x : v) x = static_cast<S>(rng.uniform(lo, hi));
  return v;
}

class Dispatch : public ::testing::TestWithParam<Target> {
 protected:
  void SetUp() override {
    if (!hilorl::cpu::built(GetParam())) GTEST_SKIP() << "not built (native build)";
    if (!hilorl::cpu::supported(GetParam())) GTEST_SKIP() << "this CPU does not run " << hilorl::cpu::name(GetParam());
  }
};

// Float: sums of up to 70 products in a different order and tanh's packet approximation.
template <class S>
constexpr double kTol = sizeof(S) == 4 ? 2e-5 : 1e-12;

template <class S>
void check_dense(Target t) {
  const nn::Ops<S>& base = nn::kernels_for(Target::baseline)->template ops<S>();
  const nn::Ops<S>& other = nn::kernels_for(t)->template ops<S>();
  nn::Rng rng(11);
  // Row counts around every vector width's split (16 x, 4 x, 1 x lanes and a remainder).
  for (int rows : {1, 5, 16, 67, 256}) {
    for (int cols : {3, 31, 70}) {
      for (int batch : {1, 2, 9}) {
        for (nn::Activation act : {nn::Activation::identity, nn::Activation::relu, nn::Activation::tanh}) {
          const std::string what = std::to_string(rows) + "x" + std::to_string(cols) + " batch " +
                                   std::to_string(batch) + " " + nn::to_string(act);
          auto w = random<S>(static_cast<size_t>(rows) * cols, rng), b = random<S>(rows, rng);
          auto x = random<S>(static_cast<size_t>(cols) * batch, rng);
          for (size_t i = 0; i < x.size(); i += 3) x[i] = 0;  // the batch-1 path skips zeros
          std::vector<int> idx(cols);
          nn::AlignedVector<S> val(cols), y0(static_cast<size_t>(rows) * batch), y1(y0.size());
          base.forward(w.data(), b.data(), rows, cols, x.data(), batch, act, y0.data(), idx.data(), val.data());
          other.forward(w.data(), b.data(), rows, cols, x.data(), batch, act, y1.data(), idx.data(), val.data());
          expect_near_all(y1, y0, kTol<S>, "forward " + what);

          auto dz = random<S>(y0.size(), rng);
          auto d0 = dz, d1 = dz;
          base.times_derivative(act, d0.data(), y0.data(), d0.size());
          other.times_derivative(act, d1.data(), y0.data(), d1.size());
          expect_near_all(d1, d0, kTol<S>, "derivative " + what);

          auto dw0 = random<S>(w.size(), rng), db0 = random<S>(b.size(), rng);
          auto dw1 = dw0, db1 = db0;
          nn::AlignedVector<S> dx0(x.size()), dx1(x.size());
          base.backward(w.data(), d0.data(), x.data(), rows, cols, batch, dw0.data(), db0.data(), dx0.data());
          other.backward(w.data(), d0.data(), x.data(), rows, cols, batch, dw1.data(), db1.data(), dx1.data());
          expect_near_all(dw1, dw0, kTol<S>, "weight gradient " + what);
          expect_near_all(db1, db0, kTol<S>, "bias gradient " + what);
          expect_near_all(dx1, dx0, kTol<S>, "input gradient " + what);
        }
      }
    }
  }
  for (size_t n : {1u, 7u, 64u, 1001u}) {
    auto g = random<S>(n, rng), p0 = random<S>(n, rng), m0 = random<S>(n, rng), v0 = random<S>(n, rng, 0, 1);
    EXPECT_NEAR(other.sum_squares(g.data(), n), base.sum_squares(g.data(), n), 1e-12 * n);
    auto p1 = p0, m1 = m0, v1 = v0;
    const nn::AdamStep<S> k{S(0.999), S(0.9), S(0.999), S(0.5), S(0.01), S(3), S(1e-8)};
    base.adam(p0.data(), m0.data(), v0.data(), g.data(), n, k);
    other.adam(p1.data(), m1.data(), v1.data(), g.data(), n, k);
    expect_near_all(p1, p0, kTol<S>, "adam p");
    expect_near_all(m1, m0, kTol<S>, "adam m");
    expect_near_all(v1, v0, kTol<S>, "adam v");
    auto s = random<S>(n, rng);
    base.polyak(p0.data(), s.data(), n, S(0.005));
    other.polyak(p1.data(), s.data(), n, S(0.005));
    expect_near_all(p1, p0, kTol<S>, "polyak");
  }
}

TEST_P(Dispatch, NnDenseFloat) { check_dense<float>(GetParam()); }
TEST_P(Dispatch, NnDenseDouble) { check_dense<double>(GetParam()); }

TEST_P(Dispatch, DlmRows) {
  const dlm::Kernels& base = *dlm::kernels_for(Target::baseline);
  const dlm::Kernels& other = *dlm::kernels_for(GetParam());
  nn::Rng rng(5);
  const uint32_t K = 32;
  for (uint32_t P : {2u, 9u, 33u, 89u}) {
    const uint32_t rows = 2 * K;
    const size_t n = static_cast<size_t>(rows) * P;
    const std::string what = "P = " + std::to_string(P);
    auto theta = random<double>(n, rng, -3, 3);
    theta[P + 1] = theta[P + 4] = 5;  // a tie: the first index wins
    std::vector<double> e0(n), e1(n);
    base.exp_rows(theta.data(), rows, P, 0.7, e0.data());
    other.exp_rows(theta.data(), rows, P, 0.7, e1.data());
    expect_near_all(e1, e0, 1e-14, "exp_rows " + what);
    std::vector<double> w0(n), w1(n);
    base.softmax_rows(theta.data(), rows, P, 0.7, w0.data());
    other.softmax_rows(theta.data(), rows, P, 0.7, w1.data());
    expect_near_all(w1, w0, 1e-14, "softmax_rows " + what);
    std::vector<uint32_t> c0(rows), c1(rows);
    base.argmax_rows(theta.data(), rows, P, c0.data());
    other.argmax_rows(theta.data(), rows, P, c1.data());
    EXPECT_EQ(c1, c0) << "argmax_rows " << what;
    EXPECT_EQ(c0[1], 1u);

    auto y = random<double>(P, rng, 0, 1), ny = y;
    for (auto& v : ny) v = 1 - v;
    // Dropout only, factorised noise, wide noise (sigma / tau > 4).
    for (auto [a, wide] : {std::pair{0.0f, false}, std::pair{0.3f, false}, std::pair{6.0f, true}}) {
      const std::string how = what + " a = " + std::to_string(a);
      dlm::NoiseDraw d{0x1234567u + P, 0x9abcdefu, a, static_cast<uint32_t>(0.2 * 16777216.0), wide, 1.0f / 0.7f};
      std::vector<float> f0(n), f1(n);
      base.noise(d, theta.data(), rows, P, f0.data());
      other.noise(d, theta.data(), rows, P, f1.data());
      expect_near_all(f1, f0, 1e-5, "noise " + how);
      for (size_t i = 0; i < n; ++i) ASSERT_EQ(f1[i] == 0, f0[i] == 0) << "noise dropout " << how << " [" << i << "]";

      std::vector<double> ones(P, 1.0);
      const double* e = wide ? ones.data() : e0.data();
      const size_t stride = wide ? 0 : P;
      std::vector<double> S0(rows), S1(rows), A0(rows), A1(rows);
      base.train_atoms(e, stride, f0.data(), y.data(), ny.data(), K, P, S0.data(), A0.data());
      other.train_atoms(e, stride, f0.data(), y.data(), ny.data(), K, P, S1.data(), A1.data());
      expect_near_all(S1, S0, 1e-13, "train_atoms norm " + how);
      expect_near_all(A1, A0, 1e-13, "train_atoms atom " + how);

      auto g = random<double>(K, rng);
      g[3] = 0;
      auto dth0 = random<double>(n, rng), gin0 = random<double>(P, rng);
      auto dth1 = dth0, gin1 = gin0;
      dlm::BackwardRows b{g.data(), A0.data(), S0.data(), y.data(), ny.data(), e, stride, f0.data(), K, P, 0.7, wide,
                          dth0.data(), gin0.data()};
      base.backward_rows(b);
      b.dtheta = dth1.data(), b.gin = gin1.data();
      other.backward_rows(b);
      expect_near_all(dth1, dth0, 1e-13, "backward_rows theta " + how);
      expect_near_all(gin1, gin0, 1e-13, "backward_rows input " + how);
    }
    std::vector<double> o0(K), o1(K);
    base.soft_layer(w0.data(), y.data(), ny.data(), K, P, o0.data());
    other.soft_layer(w0.data(), y.data(), ny.data(), K, P, o1.data());
    expect_near_all(o1, o0, 1e-14, "soft_layer " + what);
  }
}

TEST_P(Dispatch, HighwayKinematics) {
  const highway::Kernels& base = *highway::kernels_for(Target::baseline);
  const highway::Kernels& other = *highway::kernels_for(GetParam());
  nn::Rng rng(3);
  std::vector<highway::Vehicle> v(64);
  for (size_t i = 0; i < v.size(); ++i) {
    auto& c = v[i];
    c.x = rng.uniform(0, 1000), c.y = rng.uniform(-2, 14), c.heading = rng.uniform(-0.3, 0.3);
    c.cos_h = std::cos(c.heading), c.sin_h = std::sin(c.heading);
    c.speed = rng.uniform(-45, 45), c.acc = rng.uniform(-5, 5), c.steer_tan = rng.uniform(-1.7, 1.7);
    c.is_ego = i == 0, c.crashed = i % 7 == 3;
    c.has_impact = i % 5 == 1, c.impact_x = rng.uniform(-1, 1), c.impact_y = rng.uniform(-1, 1);
  }
  // Our ego (speed clamped to [0, 40]) and highway-env's (compat: [-40, 40] clips the acceleration).
  for (const highway::RoadGeometry road : {highway::RoadGeometry{4.0, 4, 0.0, 40.0, false},
                                           highway::RoadGeometry{4.0, 4, -40.0, 40.0, true}}) {
    auto v0 = v, v1 = v;
    for (int frame = 0; frame < 15; ++frame) {
      base.move_cars(v0.data(), v0.size(), 1.0 / 15, road);
      other.move_cars(v1.data(), v1.size(), 1.0 / 15, road);
    }
    for (size_t i = 0; i < v.size(); ++i) {
      const auto &a = v1[i], &b = v0[i];
      for (auto [x, y] : {std::pair{a.x, b.x}, {a.y, b.y}, {a.heading, b.heading}, {a.speed, b.speed},
                          {a.timer, b.timer}, {a.cos_h, b.cos_h}, {a.sin_h, b.sin_h}, {a.acc, b.acc}})
        EXPECT_NEAR(x, y, 1e-12 * (1 + std::fabs(y))) << "car " << i;
      EXPECT_EQ(a.lane, b.lane) << "car " << i;
      EXPECT_EQ(a.lane_mask, b.lane_mask) << "car " << i;
      EXPECT_EQ(a.crashed, b.crashed) << "car " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, Dispatch, ::testing::Values(Target::avx2, Target::avx512),
                         [](const auto& info) { return std::string(hilorl::cpu::name(info.param)); });

// Which target runs, as HILORL_CPU asks (the ctest entries set it; unset: the best usable).
TEST(Selection, FollowsTheEnvironment) {
  const char* want = std::getenv("HILORL_CPU");
  const Target sel = hilorl::cpu::selected();
  if (!want || !*want) {
    EXPECT_EQ(sel, hilorl::cpu::best());
  } else {
    const Target asked = std::string(want) == "avx512" ? Target::avx512
                         : std::string(want) == "avx2" ? Target::avx2
                                                       : Target::baseline;
    EXPECT_EQ(sel, hilorl::cpu::usable(asked) ? asked : hilorl::cpu::best());
  }
  // Every kernel set follows the one choice.
  EXPECT_EQ(&nn::kernels(), nn::kernels_for(sel));
  EXPECT_EQ(&dlm::kernels(), dlm::kernels_for(sel));
  EXPECT_EQ(&highway::kernels(), highway::kernels_for(sel));
  std::printf("selected: %s (best usable: %s)\n", hilorl::cpu::name(sel), hilorl::cpu::name(hilorl::cpu::best()));
}

}  // namespace

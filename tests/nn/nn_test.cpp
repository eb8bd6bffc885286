// Tests of hilorl::nn: finite-difference gradient checks (double), Adam on a quadratic,
// normaliser statistics, serialisation, and no allocation after warm-up.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>

#include "hilorl/nn/nn.hpp"

#include "../common/alloc_counter.hpp"

using namespace hilorl;
using nn::Activation;

namespace {

std::vector<double> random_vec(nn::Rng& rng, size_t n, double scale = 1.0) {
  std::vector<double> v(n);
  for (auto& x : v) x = scale * rng.normal();
  return v;
}

// loss(x, params) = mse(net(x), t); analytic gradients against central differences.
void check_gradients(std::vector<int> sizes, Activation hidden, Activation out, int batch, uint64_t seed) {
  nn::Rng rng(seed);
  nn::Mlp<double> net(sizes, hidden, out);
  net.init(rng);
  std::vector<double> x = random_vec(rng, static_cast<size_t>(net.inputs()) * batch);
  std::vector<double> t = random_vec(rng, static_cast<size_t>(net.outputs()) * batch);
  const size_t ny = t.size();
  std::vector<double> dy(ny), dx(x.size());
  auto loss = [&]() { return nn::mse_loss(net.forward(x.data(), batch), t.data(), ny, (double*)nullptr); };

  net.zero_grad();
  nn::mse_loss(net.forward(x.data(), batch), t.data(), ny, dy.data());
  net.backward(dy.data(), dx.data());
  std::vector<double> g(net.grads(), net.grads() + net.size());

  const double h = 1e-6;
  double worst = 0;
  for (size_t i = 0; i < net.size(); ++i) {
    double keep = net.params()[i];
    net.params()[i] = keep + h;
    double lp = loss();
    net.params()[i] = keep - h;
    double lm = loss();
    net.params()[i] = keep;
    double fd = (lp - lm) / (2 * h);
    double err = std::abs(fd - g[i]) / std::max(1e-6, std::abs(fd) + std::abs(g[i]));
    worst = std::max(worst, err);
    ASSERT_LT(err, 1e-5) << "param " << i << " fd " << fd << " analytic " << g[i];
  }
  for (size_t i = 0; i < x.size(); ++i) {
    double keep = x[i];
    x[i] = keep + h;
    double lp = loss();
    x[i] = keep - h;
    double lm = loss();
    x[i] = keep;
    double fd = (lp - lm) / (2 * h);
    double err = std::abs(fd - dx[i]) / std::max(1e-6, std::abs(fd) + std::abs(dx[i]));
    ASSERT_LT(err, 1e-5) << "input " << i << " fd " << fd << " analytic " << dx[i];
  }
}

}  // namespace

TEST(NnGradients, DenseLayerEveryActivation) {
  for (Activation a : {Activation::identity, Activation::relu, Activation::tanh})
    check_gradients({4, 3}, Activation::relu, a, 5, 11 + static_cast<int>(a));
}

TEST(NnGradients, MlpEveryHiddenAndOutputActivation) {
  uint64_t seed = 100;
  for (Activation h : {Activation::identity, Activation::relu, Activation::tanh})
    for (Activation o : {Activation::identity, Activation::relu, Activation::tanh})
      check_gradients({3, 7, 6, 2}, h, o, 4, seed++);
}

TEST(NnGradients, BatchOneUsesTheVectorPathAndAgrees) {
  check_gradients({5, 8, 3}, Activation::tanh, Activation::identity, 1, 7);
  nn::Rng rng(3);
  nn::Mlp<double> net({5, 8, 8, 3}, Activation::relu, Activation::tanh);
  net.init(rng);
  std::vector<double> x = random_vec(rng, 5 * 4);
  const double* y4 = net.forward(x.data(), 4);
  std::vector<double> all(y4, y4 + 12);
  for (int j = 0; j < 4; ++j) {
    const double* y = net.forward(x.data() + 5 * j, 1);
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(y[i], all[3 * j + i]);
  }
}

// The batch-1 kernel skips zero inputs and works in register blocks, whole vectors and a tail;
// widths here hit all three (for double and float); zeros come from x and from the ReLUs.
template <class S>
void batch_one_matches_batched(std::vector<int> sizes, double tol) {
  nn::Rng rng(11);
  nn::Mlp<S> net(sizes, Activation::relu, Activation::identity);
  net.init(rng);
  const int in = sizes.front(), out = sizes.back(), batch = 6;
  std::vector<S> x(static_cast<size_t>(in) * batch);
  for (auto& v : x) v = static_cast<S>(rng.uniform(-1, 1));
  for (int i = 0; i < in; i += 3) x[i] = 0;  // zero inputs in the first layer too
  const S* yb = net.forward(x.data(), batch);
  std::vector<S> all(yb, yb + static_cast<size_t>(out) * batch);
  for (int j = 0; j < batch; ++j) {
    const S* y = net.forward(x.data() + static_cast<size_t>(in) * j, 1);
    for (int i = 0; i < out; ++i) EXPECT_NEAR(y[i], all[static_cast<size_t>(out) * j + i], tol * (1 + std::abs(all[out * j + i])));
  }
}

TEST(NnMlp, BatchOneKernelMatchesBatchedForward) {
  batch_one_matches_batched<double>({5, 70, 37, 3}, 1e-12);
  batch_one_matches_batched<double>({9, 8, 16, 40}, 1e-12);
  batch_one_matches_batched<float>({25, 256, 256, 4}, 1e-5);
  batch_one_matches_batched<float>({3, 17, 1}, 1e-5);
}

TEST(NnGradients, MseLossValueAndGradient) {
  std::vector<double> y = {1.0, -2.0, 0.5, 3.0}, t = {0.0, -1.0, 0.5, 1.0}, dy(4);
  double l = nn::mse_loss(y.data(), t.data(), 4, dy.data());
  EXPECT_DOUBLE_EQ(l, (1.0 + 1.0 + 0.0 + 4.0) / 4.0);
  const double h = 1e-6;
  for (int i = 0; i < 4; ++i) {
    auto yp = y, ym = y;
    yp[i] += h, ym[i] -= h;
    double fd = (nn::mse_loss(yp.data(), t.data(), 4, (double*)nullptr) -
                 nn::mse_loss(ym.data(), t.data(), 4, (double*)nullptr)) / (2 * h);
    EXPECT_NEAR(dy[i], fd, 1e-8);
  }
  nn::mse_loss(y.data(), t.data(), 4, dy.data(), 0.5);
  EXPECT_DOUBLE_EQ(dy[3], 0.5 * 2 * 2.0 / 4);
}

TEST(NnMlp, GradientsAccumulateAndCanBeSkipped) {
  nn::Rng rng(5);
  nn::Mlp<double> net({3, 4, 2}, Activation::relu, Activation::identity);
  net.init(rng);
  auto x = random_vec(rng, 3 * 6), dy = random_vec(rng, 2 * 6);
  net.zero_grad();
  net.forward(x.data(), 6);
  net.backward(dy.data(), nullptr);
  std::vector<double> once(net.grads(), net.grads() + net.size());
  net.backward(dy.data(), nullptr);
  for (size_t i = 0; i < net.size(); ++i) EXPECT_DOUBLE_EQ(net.grads()[i], 2 * once[i]);
  std::vector<double> dx1(18), dx2(18);
  net.backward(dy.data(), dx1.data(), false);  // input gradient only
  for (size_t i = 0; i < net.size(); ++i) EXPECT_DOUBLE_EQ(net.grads()[i], 2 * once[i]);
  net.backward(dy.data(), dx2.data(), true);
  EXPECT_EQ(dx1, dx2);
}

TEST(NnMlp, FloatMatchesDoubleAndLayoutIsFlat) {
  nn::Rng rng(9);
  nn::Mlp<double> d({6, 16, 16, 2}, Activation::relu, Activation::tanh);
  d.init(rng);
  EXPECT_EQ(d.size(), size_t(6 * 16 + 16 + 16 * 16 + 16 + 16 * 2 + 2));
  // W_0 (16 x 6, column-major) starts the buffer; b_0 follows.
  EXPECT_EQ(&d.weight(0)(1, 0), d.params() + 1);
  EXPECT_EQ(&d.weight(0)(0, 1), d.params() + 16);
  EXPECT_EQ(&d.bias(0)(0), d.params() + 96);
  nn::Mlp<float> f({6, 16, 16, 2}, Activation::relu, Activation::tanh);
  for (size_t i = 0; i < d.size(); ++i) f.params()[i] = static_cast<float>(d.params()[i]);
  auto x = random_vec(rng, 6 * 10);
  std::vector<float> xf(x.begin(), x.end());
  const double* yd = d.forward(x.data(), 10);
  const float* yf = f.forward(xf.data(), 10);
  for (int i = 0; i < 20; ++i) EXPECT_NEAR(yd[i], yf[i], 1e-5);
  // A copy is independent and computes the same.
  nn::Mlp<double> c = d;
  c.params()[0] += 1;
  EXPECT_NE(c.params()[0], d.params()[0]);
}

TEST(NnMlp, InitIsSeededAndBounded) {
  nn::Mlp<float> a({10, 20, 1}, Activation::relu, Activation::identity), b = a;
  nn::Rng r1(42), r2(42);
  a.init(r1, 0.1);
  b.init(r2, 0.1);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a.params()[i], b.params()[i]);
  for (int i = 0; i < 200; ++i) EXPECT_LE(std::abs(a.weight(0).data()[i]), 1.0 / std::sqrt(10.0));
  for (int i = 0; i < 20; ++i) EXPECT_LE(std::abs(a.weight(1).data()[i]), 0.1 / std::sqrt(20.0));
}

TEST(NnMlp, RejectsBadShapesWithAMessage) {
  try {
    nn::Mlp<float> bad({3, 0, 2}, Activation::relu, Activation::identity);
    FAIL();
  } catch (const sdk::Error& e) {
    EXPECT_EQ(e.status, HLR_ERR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(e.what()).find("size[1]"), std::string::npos);
  }
  EXPECT_THROW(nn::activation_from_string("sigmoidish"), sdk::Error);
}

TEST(NnAdam, MinimisesAQuadratic) {
  // f(p) = 0.5 sum a_i (p_i - c_i)^2
  const std::vector<double> a = {1.0, 10.0, 0.1}, c = {3.0, -2.0, 0.5};
  std::vector<double> p = {0, 0, 0}, g(3);
  nn::Adam<double> opt(3, {.lr = 0.05});
  // Adam's first step moves every coordinate by lr against its gradient's sign.
  for (int i = 0; i < 3; ++i) g[i] = a[i] * (p[i] - c[i]);
  opt.step(p.data(), g.data());
  EXPECT_NEAR(p[0], 0.05, 1e-6);
  EXPECT_NEAR(p[1], -0.05, 1e-6);
  EXPECT_NEAR(p[2], 0.05, 1e-6);
  for (int s = 0; s < 3000; ++s) {
    for (int i = 0; i < 3; ++i) g[i] = a[i] * (p[i] - c[i]);
    opt.step(p.data(), g.data());
  }
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p[i], c[i], 1e-3);
  EXPECT_EQ(opt.steps(), 3001u);
}

TEST(NnAdam, WeightDecayAndClipping) {
  std::vector<float> p = {2.0f, -4.0f}, zero = {0, 0};
  nn::Adam<float> wd(2, {.lr = 0.1, .weight_decay = 0.5});
  wd.step(p.data(), zero.data());
  EXPECT_FLOAT_EQ(p[0], 2.0f * 0.95f);
  EXPECT_FLOAT_EQ(p[1], -4.0f * 0.95f);
  // Clipping to norm 1 equals feeding the rescaled gradient to an unclipped optimiser.
  std::vector<double> p1 = {1, 1}, p2 = {1, 1};
  nn::Adam<double> clipped(2, {.lr = 0.01, .max_grad_norm = 1.0}), plain(2, {.lr = 0.01});
  for (int s = 0; s < 5; ++s) {
    std::vector<double> g = {30.0 * (s + 1), -40.0};
    double norm = std::hypot(g[0], g[1]);
    EXPECT_NEAR(clipped.step(p1.data(), g.data()), norm, 1e-9);
    std::vector<double> gs = {g[0] / norm, g[1] / norm};
    plain.step(p2.data(), gs.data());
  }
  EXPECT_NEAR(p1[0], p2[0], 1e-9);
  EXPECT_NEAR(p1[1], p2[1], 1e-9);
}

// Same numbers wherever the buffers happen to lie: heap blocks are only 16-byte aligned, and a
// vectorised reduction that peels up to the first aligned element sums in another order at each
// offset (runs that allocate differently then drift apart in the last bits, and chaotically).
template <class S>
void expect_adam_independent_of_alignment(int n) {
  nn::Rng rng(5);
  std::vector<S> p0(n), g0(n);
  for (int i = 0; i < n; ++i) p0[i] = static_cast<S>(rng.normal()), g0[i] = static_cast<S>(3 * rng.normal());
  std::vector<S> first;
  double first_norm = 0;
  for (int offset = 0; offset < 16; ++offset) {
    std::vector<S> pb(n + 16), gb(n + 16);
    S* p = pb.data() + offset;
    S* g = gb.data() + offset;
    std::copy(p0.begin(), p0.end(), p);
    nn::Adam<S> opt(n, {.lr = 0.01, .weight_decay = 0.001, .max_grad_norm = 0.5});
    double norm = 0;
    for (int step = 0; step < 3; ++step) {
      for (int i = 0; i < n; ++i) g[i] = g0[i] * static_cast<S>(step + 1);
      norm = opt.step(p, g);
    }
    if (offset == 0) {
      first.assign(p, p + n), first_norm = norm;
      continue;
    }
    EXPECT_EQ(norm, first_norm) << "offset " << offset;
    for (int i = 0; i < n; ++i) ASSERT_EQ(p[i], first[i]) << "offset " << offset << " element " << i;
  }
}

TEST(NnAdam, TheSameNumbersAtEveryBufferAlignment) {
  expect_adam_independent_of_alignment<double>(1003);
  expect_adam_independent_of_alignment<float>(1003);
}

TEST(NnNorm, MatchesDirectStatisticsAndClips) {
  nn::Rng rng(1);
  const int d = 3;
  std::vector<double> all;
  nn::RunningNorm norm(d, 2.0, 0.0);
  EXPECT_DOUBLE_EQ(norm.var()[0], 1.0);
  int sizes[] = {1, 7, 30, 2, 100};
  for (int b : sizes) {
    std::vector<double> x(static_cast<size_t>(d) * b);
    for (int j = 0; j < b; ++j)
      for (int i = 0; i < d; ++i) x[j * d + i] = 5.0 * i - 3.0 + (i + 1) * rng.normal();
    norm.update(x.data(), b);
    all.insert(all.end(), x.begin(), x.end());
  }
  const int n = static_cast<int>(all.size()) / d;
  EXPECT_DOUBLE_EQ(norm.count(), n);
  for (int i = 0; i < d; ++i) {
    double m = 0, v = 0;
    for (int j = 0; j < n; ++j) m += all[j * d + i];
    m /= n;
    for (int j = 0; j < n; ++j) v += (all[j * d + i] - m) * (all[j * d + i] - m);
    v /= n;
    EXPECT_NEAR(norm.mean()[i], m, 1e-10);
    EXPECT_NEAR(norm.var()[i], v, 1e-9);
  }
  double x[3] = {norm.mean()[0] + std::sqrt(norm.var()[0]), 1e6, -1e6};
  float out[3];
  norm.normalize(x, 1, out);
  EXPECT_NEAR(out[0], 1.0f, 1e-5);
  EXPECT_FLOAT_EQ(out[1], 2.0f);
  EXPECT_FLOAT_EQ(out[2], -2.0f);
}

TEST(NnPolyak, KnownValues) {
  std::vector<float> t = {1, 2}, s = {3, -2};
  nn::polyak(t.data(), s.data(), 2, 0.25f);
  EXPECT_FLOAT_EQ(t[0], 1.5f);
  EXPECT_FLOAT_EQ(t[1], 1.0f);
}

TEST(NnRng, SeededAndSane) {
  nn::Rng a(7), b(7), c(8);
  EXPECT_EQ(a.next(), b.next());
  EXPECT_NE(a.next(), c.next());
  double m = 0, v = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    double z = a.normal();
    m += z, v += z * z;
  }
  m /= n, v = v / n - m * m;
  EXPECT_NEAR(m, 0.0, 0.03);
  EXPECT_NEAR(v, 1.0, 0.05);
  for (int i = 0; i < 1000; ++i) EXPECT_LT(a.below(7), 7u);
  nn::Rng u(0);
  EXPECT_EQ(u.next(), nn::Rng(0).next());
}

TEST(NnSerialise, RoundTripAndRejectsTruncation) {
  nn::Rng rng(2);
  nn::Mlp<float> net({4, 8, 2}, Activation::tanh, Activation::identity);
  net.init(rng);
  nn::Adam<float> opt(net.size(), {});
  std::vector<float> g(net.size(), 0.1f);
  opt.step(net.params(), g.data());
  nn::RunningNorm norm(4);
  std::vector<double> x = random_vec(rng, 4 * 5);
  norm.update(x.data(), 5);

  sdk::Writer w;
  net.save(w);
  opt.save(w);
  norm.save(w);

  nn::Mlp<float> net2({4, 8, 2}, Activation::tanh, Activation::identity);
  nn::Adam<float> opt2(net2.size(), {});
  nn::RunningNorm norm2(4);
  sdk::Reader r(w.bytes.data(), w.bytes.size(), "blob");
  net2.load(r, "actor");
  opt2.load(r, "actor optimiser");
  norm2.load(r, "obs normaliser");
  EXPECT_TRUE(r.at_end());
  EXPECT_EQ(std::vector<float>(net.params(), net.params() + net.size()),
            std::vector<float>(net2.params(), net2.params() + net2.size()));
  EXPECT_EQ(opt2.steps(), 1u);
  EXPECT_EQ(norm2.mean(), norm.mean());
  sdk::Writer w2;
  net2.save(w2);
  opt2.save(w2);
  norm2.save(w2);
  EXPECT_EQ(w.bytes, w2.bytes);

  // Every truncation is rejected as corrupt, and a failed load leaves the network unchanged.
  for (size_t cut = 0; cut < w.bytes.size(); ++cut) {
    nn::Mlp<float> n3({4, 8, 2}, Activation::tanh, Activation::identity);
    nn::Adam<float> o3(n3.size(), {});
    nn::RunningNorm m3(4);
    sdk::Reader r3(w.bytes.data(), cut, "blob");
    try {
      n3.load(r3, "actor");
      o3.load(r3, "opt");
      m3.load(r3, "norm");
      FAIL() << "accepted a blob cut at " << cut;
    } catch (const sdk::Error& e) {
      EXPECT_EQ(e.status, HLR_ERR_CORRUPT);
    }
  }
  nn::Mlp<float> keep({4, 8, 2}, Activation::tanh, Activation::identity);
  sdk::Reader rcut(w.bytes.data(), 40, "blob");
  EXPECT_THROW(keep.load(rcut, "actor"), sdk::Error);
  for (size_t i = 0; i < keep.size(); ++i) EXPECT_EQ(keep.params()[i], 0.0f);
  // A different shape is rejected with the culprit named.
  nn::Mlp<float> other({4, 9, 2}, Activation::tanh, Activation::identity);
  sdk::Reader r4(w.bytes.data(), w.bytes.size(), "blob");
  try {
    other.load(r4, "actor");
    FAIL();
  } catch (const sdk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("actor: size[1] differs"), std::string::npos) << e.what();
  }
}

TEST(NnAlloc, NoAllocationAfterWarmUp) {
  nn::Rng rng(4);
  nn::Mlp<float> net({25, 256, 256, 4}, Activation::relu, Activation::tanh);
  net.init(rng);
  nn::Adam<float> opt(net.size(), {.max_grad_norm = 1.0});
  std::vector<float> x(25 * 256, 0.5f), dy(4 * 256, 0.01f), dx(25 * 256);
  for (int b : {256, 1}) {
    net.forward(x.data(), b);
    net.backward(dy.data(), dx.data());
  }
  opt.step(net.params(), net.grads());
  g_mallocs = 0;
  g_counting = true;
  for (int b : {256, 128, 1, 7}) {
    net.zero_grad();
    net.forward(x.data(), b);
    net.backward(dy.data(), dx.data());
    opt.step(net.params(), net.grads());
  }
  g_counting = false;
  EXPECT_EQ(g_mallocs.load(), 0);
  // The counter works: a larger batch grows the workspaces.
  std::vector<float> big(25 * 300, 0.5f);
  g_counting = true;
  net.forward(big.data(), 300);
  g_counting = false;
  EXPECT_GT(g_mallocs.load(), 0);
}

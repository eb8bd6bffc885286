// Benchmark of the DLM planner model (not run by ctest):
//   taskset -c 0 <build>/bin/bench_planner_dlm
// forward latency at batch 1 (hard circuit; soft noise-free softmax recomputed per call), and a
// training step = forward with per-sample Gumbel noise + dropout, backward into the gradient
// buffer, at batch 256 and 2048 (C = 88, D = 7 highway; C = 64, D = 3 fetch; K = 32, 4 options).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "dlm_model.hpp"
#include "hilorl/nn/nn.hpp"

namespace {

using hilorl::dlm::Model;

Model make(uint32_t C, uint32_t D) {
  Model m;
  m.reshape({C, 4, D, 32, false});
  m.init(7);
  return m;
}

std::vector<double> inputs(uint32_t batch, uint32_t C) {
  std::vector<double> x(static_cast<size_t>(batch) * C);
  uint64_t s = 99;
  for (auto& v : x) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    v = static_cast<double>(s >> 11) * 0x1.0p-53;
  }
  return x;
}

void BM_ForwardHard(benchmark::State& st) {
  const uint32_t C = st.range(0), D = st.range(1);
  Model m = make(C, D);
  auto x = inputs(1, C);
  double logits[4];
  for (auto _ : st) {
    m.forward_hard(1, x.data(), logits);
    benchmark::DoNotOptimize(logits);
  }
}

void BM_ForwardSoft(benchmark::State& st) {
  const uint32_t C = st.range(0), D = st.range(1);
  Model m = make(C, D);
  auto x = inputs(1, C);
  double logits[4];
  for (auto _ : st) {
    m.forward_soft(1, x.data(), 1.0, logits);
    benchmark::DoNotOptimize(logits);
  }
}

void BM_TrainStep(benchmark::State& st) {
  const uint32_t C = st.range(0), D = st.range(1), B = st.range(2);
  Model m = make(C, D);
  auto x = inputs(B, C);
  std::vector<double> logits(static_cast<size_t>(B) * 4), dl(static_cast<size_t>(B) * 4, 1e-3);
  uint64_t seed = 1;
  for (auto _ : st) {
    m.forward_train(B, x.data(), seed++, {1.0, 0.1, 0.001}, logits.data());
    m.backward(dl.data(), nullptr);
    benchmark::DoNotOptimize(m.grads());
  }
  st.SetItemsProcessed(st.iterations() * B);
}

void BM_TrainForward(benchmark::State& st) {
  const uint32_t C = st.range(0), D = st.range(1), B = st.range(2);
  Model m = make(C, D);
  auto x = inputs(B, C);
  std::vector<double> logits(static_cast<size_t>(B) * 4);
  uint64_t seed = 1;
  for (auto _ : st) {
    m.forward_train(B, x.data(), seed++, {1.0, 0.1, 0.001}, logits.data());
    benchmark::DoNotOptimize(logits.data());
  }
  st.SetItemsProcessed(st.iterations() * B);
}

}  // namespace

BENCHMARK(BM_ForwardHard)->Args({88, 7})->Args({64, 3})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ForwardSoft)->Args({88, 7})->Args({64, 3})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TrainForward)->Args({88, 7, 256})->Args({64, 3, 256})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrainStep)
    ->Args({88, 7, 256})
    ->Args({88, 7, 2048})
    ->Args({64, 3, 256})
    ->Args({64, 3, 2048})
    ->Unit(benchmark::kMillisecond);


namespace {
void BM_TrainForwardNoNoise(benchmark::State& st) {
  Model m = make(88, 7);
  auto x = inputs(256, 88);
  std::vector<double> logits(256 * 4);
  for (auto _ : st) {
    m.forward_train(256, x.data(), 1, {1.0, 0.0, 0.0}, logits.data());
    benchmark::DoNotOptimize(logits.data());
  }
}
}  // namespace
BENCHMARK(BM_TrainForwardNoNoise)->Unit(benchmark::kMillisecond);
namespace {
// Like-for-like with the PyTorch reference's training step: per-sample noise, DLM forward,
// PPO-clip loss on the logits, a 64-64 critic over the inputs with a 0.5-weighted MSE value
// loss, backward through both, one Adam step on all parameters.
void BM_PpoStep(benchmark::State& st) {
  const uint32_t C = st.range(0), D = st.range(1), B = st.range(2), n = 4;
  Model m = make(C, D);
  hilorl::nn::Mlp<double> critic({static_cast<int>(C), 64, 64, 1}, hilorl::nn::Activation::relu,
                                 hilorl::nn::Activation::identity);
  hilorl::nn::Rng rng(3);
  critic.init(rng);
  hilorl::nn::Adam<double> opt_actor(m.param_count(), {}), opt_critic(critic.size(), {});
  auto x = inputs(B, C);
  std::vector<double> logits(static_cast<size_t>(B) * n), dl(logits.size()), old(B), adv(B), ret(B), dv(B);
  std::vector<uint32_t> act(B);
  uint64_t s = 5;
  for (uint32_t b = 0; b < B; ++b) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    act[b] = static_cast<uint32_t>(s >> 62);
    old[b] = -1.386 + 0.1 * (static_cast<double>(s >> 40 & 0xFFFF) / 65536 - 0.5);
    adv[b] = static_cast<double>(s >> 20 & 0xFFFF) / 32768 - 1;
    ret[b] = static_cast<double>(s >> 4 & 0xFFFF) / 32768 - 1;
  }
  uint64_t seed = 1;
  for (auto _ : st) {
    std::fill(m.grads(), m.grads() + m.param_count(), 0.0);
    critic.zero_grad();
    m.forward_train(B, x.data(), seed++, {1.0, 0.1, 0.001}, logits.data());
    for (uint32_t b = 0; b < B; ++b) {
      const double* z = &logits[static_cast<size_t>(b) * n];
      double mx = z[0];
      for (uint32_t o = 1; o < n; ++o) mx = std::max(mx, z[o]);
      double sum = 0, p[4];
      for (uint32_t o = 0; o < n; ++o) sum += (p[o] = std::exp(z[o] - mx));
      for (uint32_t o = 0; o < n; ++o) p[o] /= sum;
      const double ratio = p[act[b]] / std::exp(old[b]);
      const bool active = adv[b] >= 0 ? ratio < 1.2 : ratio > 0.8;
      const double g = active ? -ratio * adv[b] / B : 0.0;  // d loss / d logp
      for (uint32_t o = 0; o < n; ++o) dl[static_cast<size_t>(b) * n + o] = g * ((o == act[b]) - p[o]);
    }
    m.backward(dl.data(), nullptr);
    const double* v = critic.forward(x.data(), static_cast<int>(B));
    hilorl::nn::mse_loss(v, ret.data(), B, dv.data(), 0.5);
    critic.backward(dv.data(), nullptr);
    opt_actor.step(m.params(), m.grads());
    opt_critic.step(critic.params(), critic.grads());
    benchmark::DoNotOptimize(m.params());
  }
  st.SetItemsProcessed(st.iterations() * B);
}
}  // namespace
BENCHMARK(BM_PpoStep)->Args({88, 7, 256})->Args({88, 7, 2048})->Args({64, 3, 256})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();

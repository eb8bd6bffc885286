// policy.ddpg speed: one full update (replay sampling, target, critic(s), actor, Polyak) and
// batch-1 act latency, on the shapes of /work/shared/bench-reference/torch/bench_ddpg.py
// (obs 25, action 4). "ddpg" is the reference's algorithm (one critic, actor every update, no
// target smoothing); "td3" is this component's default (twin critics, delay 2, smoothing).
//   taskset -c 0 ./bench_ddpg --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "ddpg.hpp"

namespace {

using namespace hilorl;

std::unique_ptr<ddpg::Ddpg> make(int hidden, int batch, bool td3) {
  std::string h = "[" + std::to_string(hidden) + ", " + std::to_string(hidden) + "]";
  std::string user = R"({"actor_hidden": )" + h + R"(, "critic_hidden": )" + h +
                     R"(, "batch_size": )" + std::to_string(batch) +
                     R"(, "buffer_size": 10000, "warmup_steps": 0, "twin_critics": )" + (td3 ? "true" : "false") +
                     R"(, "policy_delay": )" + (td3 ? "2" : "1") + R"(, "target_smoothing": )" +
                     (td3 ? "true" : "false") + "}";
  sdk::Config cfg(user.c_str(), ddpg::kDefaultsJson, "policy.ddpg");
  auto d = std::make_unique<ddpg::Ddpg>(ddpg::Config::from(cfg));
  std::vector<std::string> on(25, "o"), an(4, "a");
  d->bind(sdk::Box(std::vector<double>(25, -10), std::vector<double>(25, 10), on),
          sdk::Box(std::vector<double>(4, -1), std::vector<double>(4, 1), an), 1);
  nn::Rng rng(2);
  std::vector<double> o(25), o2(25), a(4);
  for (int t = 0; t < 5000; ++t) {
    for (auto& x : o) x = rng.normal();
    for (auto& x : o2) x = rng.normal();
    for (auto& x : a) x = rng.uniform(-1, 1);
    d->observe(o.data(), a.data(), rng.normal(), o2.data(), rng.uniform() < 0.05);
  }
  return d;
}

void BM_Update(benchmark::State& state) {
  const int hidden = static_cast<int>(state.range(0)), batch = static_cast<int>(state.range(1));
  const bool td3 = state.range(2) != 0;
  auto d = make(hidden, batch, td3);
  for (int i = 0; i < 20; ++i) d->update(1);  // warm-up: workspaces, caches
  for (auto _ : state) {
    hlr_policy_stats st = d->update(1);
    benchmark::DoNotOptimize(st);
  }
  state.SetLabel(std::string(td3 ? "td3" : "ddpg") + " hidden " + std::to_string(hidden) + " batch " +
                 std::to_string(batch));
}

void BM_Act(benchmark::State& state) {
  const int hidden = static_cast<int>(state.range(0));
  auto d = make(hidden, 64, true);
  std::vector<double> o(25, 0.3), a(4);
  for (auto _ : state) {
    d->act(1, o.data(), false, a.data());
    benchmark::DoNotOptimize(a.data());
  }
  state.SetLabel("batch 1, hidden " + std::to_string(hidden));
}

BENCHMARK(BM_Update)->Args({256, 256, 0})->Args({256, 128, 0})->Args({64, 256, 0})->Args({64, 128, 0})
    ->Args({256, 256, 1})->Args({64, 128, 1})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Act)->Arg(256)->Arg(64)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

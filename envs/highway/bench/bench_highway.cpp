// Env steps per second (random actions, one thread) for highway-v0's configuration and for the
// plugin's default, and the collision culling variants. Run pinned: taskset -c 0 bench_highway
#include <benchmark/benchmark.h>

#include <algorithm>
#include <vector>

#include "highway_sim.hpp"

namespace {

highway::Config highway_v0(highway::Culling cull) {
  highway::Config c;  // 4 lanes, 50 vehicles, all-pairs collisions (other cars check too)
  c.simulation_frequency = 15;
  c.policy_frequency = 1;
  c.duration = 40;
  c.offroad_terminal = false;  // highway-env: leaving the road does not end the episode
  c.collision_culling = cull;
  return c;
}

// highway-v0 as highway-env runs it (compat "highway-env", its ego may reverse).
highway::Config highway_v0_compat(highway::Culling cull) {
  highway::Config c = highway_v0(cull);
  c.compat = highway::Compat::HighwayEnv;
  c.observation = highway::ObsKind::Kinematics;
  c.ego_speed_range[0] = -40;
  return c;
}

highway::Config plugin_default(highway::Culling cull) {
  highway::Config c;
  c.collision_culling = cull;
  return c;
}

void run(benchmark::State& state, const highway::Config& cfg, bool profile) {
  highway::Sim sim(cfg);
  highway::Rng rng(7);
  uint64_t episode = 0;
  sim.reset(episode);
  sim.set_profiling(profile);
  const uint32_t max_steps = cfg.max_episode_steps();
  uint64_t steps = 0;
  highway::Profile total;
  for (auto _ : state) {
    const highway::StepOut o = sim.step(rng.uniform(-1, 1), rng.uniform(-1, 1));
    ++steps;
    if (o.terminated || sim.steps() >= max_steps) {
      if (profile) {
        const auto& p = sim.profile();
        total.act_s += p.act_s, total.step_s += p.step_s, total.sort_s += p.sort_s, total.collide_s += p.collide_s;
        total.mobil_s += p.mobil_s, total.frames += p.frames, total.mobil_calls += p.mobil_calls;
        total.candidate_pairs += p.candidate_pairs, total.swept_hits += p.swept_hits;
      }
      sim.reset(++episode);
      sim.set_profiling(profile);
    }
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["episodes"] = static_cast<double>(episode);
  if (profile && total.frames) {
    const double f = static_cast<double>(total.frames);
    state.counters["act_us_per_frame"] = total.act_s / f * 1e6;
    state.counters["mobil_us_per_frame"] = total.mobil_s / f * 1e6;
    state.counters["move_us_per_frame"] = total.step_s / f * 1e6;
    state.counters["sort_us_per_frame"] = total.sort_s / f * 1e6;
    state.counters["collide_us_per_frame"] = total.collide_s / f * 1e6;
    state.counters["pairs_per_frame"] = static_cast<double>(total.candidate_pairs) / f;
  }
}

void BM_HighwayV0_Sweep(benchmark::State& s) { run(s, highway_v0(highway::Culling::Sweep), false); }
void BM_HighwayV0_FclBroadphase(benchmark::State& s) { run(s, highway_v0(highway::Culling::FclBroadphase), false); }
void BM_HighwayV0_AllPairs(benchmark::State& s) { run(s, highway_v0(highway::Culling::AllPairs), false); }
void BM_HighwayV0_Profiled(benchmark::State& s) { run(s, highway_v0(highway::Culling::Sweep), true); }
void BM_HighwayV0Compat_Sweep(benchmark::State& s) { run(s, highway_v0_compat(highway::Culling::Sweep), false); }
void BM_HighwayV0Compat_Profiled(benchmark::State& s) { run(s, highway_v0_compat(highway::Culling::Sweep), true); }
void BM_Default_Sweep(benchmark::State& s) { run(s, plugin_default(highway::Culling::Sweep), false); }
void BM_Default_FclBroadphase(benchmark::State& s) { run(s, plugin_default(highway::Culling::FclBroadphase), false); }

// The culling stage alone, on a mid-episode highway-v0 snapshot (51 cars).
void cull(benchmark::State& state, highway::Culling kind) {
  highway::Sim sim(highway_v0(highway::Culling::Sweep));
  sim.reset(3);
  for (int t = 0; t < 10; ++t) sim.step(0, 0);
  std::vector<int32_t> order(sim.vehicles().size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int32_t>(i);
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return sim.vehicles()[a].x < sim.vehicles()[b].x; });
  highway::Culler culler(kind);
  std::vector<std::pair<int32_t, int32_t>> pairs;
  pairs.reserve(4096);
  for (auto _ : state) {
    culler.candidates(sim.vehicles(), order, 1.0 / 15, pairs);
    benchmark::DoNotOptimize(pairs.data());
  }
  state.counters["pairs"] = static_cast<double>(pairs.size());
}
void BM_Cull_Sweep(benchmark::State& s) { cull(s, highway::Culling::Sweep); }
void BM_Cull_FclBroadphase(benchmark::State& s) { cull(s, highway::Culling::FclBroadphase); }
void BM_Cull_AllPairs(benchmark::State& s) { cull(s, highway::Culling::AllPairs); }

void BM_Reset(benchmark::State& state) {
  highway::Sim sim(highway_v0(highway::Culling::Sweep));
  uint64_t seed = 0;
  for (auto _ : state) sim.reset(++seed);
}

}  // namespace

BENCHMARK(BM_HighwayV0_Sweep)->MinTime(2.0);
BENCHMARK(BM_HighwayV0_FclBroadphase)->MinTime(2.0);
BENCHMARK(BM_HighwayV0_AllPairs)->MinTime(2.0);
BENCHMARK(BM_HighwayV0_Profiled)->MinTime(2.0);
BENCHMARK(BM_HighwayV0Compat_Sweep)->MinTime(2.0);
BENCHMARK(BM_HighwayV0Compat_Profiled)->MinTime(2.0);
BENCHMARK(BM_Default_Sweep)->MinTime(2.0);
BENCHMARK(BM_Default_FclBroadphase)->MinTime(2.0);
BENCHMARK(BM_Cull_Sweep);
BENCHMARK(BM_Cull_FclBroadphase);
BENCHMARK(BM_Cull_AllPairs);
BENCHMARK(BM_Reset);

BENCHMARK_MAIN();

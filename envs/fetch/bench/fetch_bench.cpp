// Env steps per second of the Fetch task on each engine, one thread, under random actions and
// under the scripted grasping controller. Not run by ctest:
//   taskset -c 0 <build>/bin/hilorl_fetch_bench
#include <benchmark/benchmark.h>

#include <chrono>

#include "hilorl_fetch/scripted.hpp"
#include "hilorl_fetch/task.hpp"

namespace {

using namespace hilorl::fetch;

std::unique_ptr<Physics> make(int engine) { return engine == 0 ? make_bullet_physics() : make_ode_physics(); }

struct Rng {
  uint64_t s;
  double uniform() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return -1.0 + 2.0 * ((z >> 11) * 0x1.0p-53);
  }
};

// state.range(0): 0 = Bullet, 1 = ODE; state.range(1): 0 = random actions, 1 = scripted.
void BM_FetchStep(benchmark::State& state) {
  TaskConfig cfg;
  FetchTask task(cfg, make(static_cast<int>(state.range(0))));
  const bool scripted = state.range(1) == 1;
  std::vector<std::string> names(kObservationNames, kObservationNames + obs::kDim);
  const ScriptedIndex ix = ScriptedIndex::bind(names);
  const ScriptedParams params;
  double o[obs::kDim], a[4];
  Rng rng{1};
  uint64_t seed = 0, steps = 0, episodes = 0, successes = 0, resets_ns = 0;
  uint32_t t = 0;
  task.reset(seed++, o);
  for (auto _ : state) {
    if (scripted)
      scripted_action(ix, params, o, a);
    else
      for (double& x : a) x = rng.uniform();
    StepOutcome r = task.step(a, o);
    ++steps;
    if (r.terminated || ++t >= cfg.max_episode_steps) {
      successes += task.task_success();
      ++episodes;
      t = 0;
      auto t0 = std::chrono::steady_clock::now();
      task.reset(seed++, o);  // counted in the time: resets are part of running episodes
      resets_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
    }
  }
  state.SetItemsProcessed(static_cast<int64_t>(steps));
  state.counters["env_steps/s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["substep_us"] = benchmark::Counter(static_cast<double>(steps * cfg.substeps),
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["success"] = episodes ? double(successes) / double(episodes) : 0.0;
  state.counters["reset_us"] = episodes ? resets_ns / 1e3 / double(episodes) : 0.0;
  state.SetLabel(std::string(task.engine()) + (scripted ? " scripted" : " random"));
}
BENCHMARK(BM_FetchStep)->ArgsProduct({{0, 1}, {0, 1}})->MinTime(2.0)->Unit(benchmark::kMicrosecond);

// One bare physics substep (no task logic) with the cube resting and the gripper hovering.
void BM_PhysicsSubstep(benchmark::State& state) {
  TaskConfig cfg;
  FetchTask task(cfg, make(static_cast<int>(state.range(0))));
  double o[obs::kDim];
  task.skill_reset(kLift, 1, o);  // grasped: the contact-heavy case
  const double hold[4] = {0, 0, 0, -1};
  for (auto _ : state) task.step(hold, o);
  state.counters["substep_us"] = benchmark::Counter(static_cast<double>(state.iterations() * cfg.substeps),
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel(std::string(task.engine()) + " holding the cube");
}
BENCHMARK(BM_PhysicsSubstep)->Arg(0)->Arg(1)->MinTime(1.0)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

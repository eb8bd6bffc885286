"""Benchmarks of the Python package (not tests: numbers, not pass / fail).

  taskset -c 0 python3 bench.py step      # env.step from Python against the C++ step, one core
  taskset -c 0 python3 bench.py highway   # highway-v0 steps/s from Python against `hilorl rollout`
  python3 bench.py vector                 # VectorEnv on 2 threads against one env (needs 2 cores)

Each measurement is repeated (--repeat, default 9), interleaved with what it is compared to, and the
median printed. HILORL_CLI names the
hilorl binary for `highway` (default: build/bin/hilorl).
"""
import argparse
import json
import os
import statistics
import subprocess
import time

import numpy as np

import hilorl

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def python_steps(env, actions, seed=0):
    """Seconds for len(actions) env.step calls from Python (seeded resets at episode ends)."""
    env.reset(seed=seed)
    step, reset = env.step, env.reset
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            seed += 1
            reset(seed=seed)
    return time.perf_counter() - start


def bench_step(repeat, n):
    """Interleaved C++ / Python pairs; the overhead is the median of the pairs' differences."""
    for env_id in ("env.waypoints", "env.highway"):
        env = hilorl.make(env_id)
        action = np.zeros(env.action_space.shape)
        actions = [action] * n
        cpp, py = [], []
        for _ in range(repeat):
            cpp.append(hilorl._hilorl.time_steps(env._core, action, n) / n)
            py.append(python_steps(env, actions) / n)
        over = statistics.median(p - c for p, c in zip(py, cpp))
        print(f"{env_id}: C++ step {statistics.median(cpp) * 1e6:.2f} us, Python env.step {statistics.median(py) * 1e6:.2f} us, "
              f"overhead {over * 1e6:.2f} us per step (median of {repeat} interleaved pairs of {n} steps)")


def bench_highway(repeat, episodes):
    """Interleaved (rollout, Python, rollout, ...) so that load from elsewhere hits both alike."""
    cli = os.environ.get("HILORL_CLI", os.path.join(ROOT, "build", "bin", "hilorl"))
    env = hilorl.make("env.highway")
    rng = np.random.default_rng(0)
    rollout, py, lengths = [], [], []
    for i in range(repeat):
        out = json.loads(subprocess.run([cli, "rollout", "--env", "env.highway", "--policy", "random", "--episodes",
                                         str(episodes), "--seed", str(i), "--json"],
                                        check=True, capture_output=True, text=True).stdout)
        rollout.append(out["steps_per_second"])
        lengths.append(out["mean_length"])
        # random actions as `--policy random` draws them (uniform in the bounds), drawn beforehand
        actions = rng.uniform(-1, 1, size=(episodes * env.max_episode_steps, 2))
        steps, ended, seed = 0, 0, 1000 * i
        env.reset(seed=seed)
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            steps += 1
            if terminated or truncated:
                ended += 1
                if ended == episodes:
                    break
                env.reset(seed=seed + ended)
        py.append(steps / (time.perf_counter() - start))
        lengths.append(steps / episodes)
    r, p = statistics.median(rollout), statistics.median(py)
    print(f"highway-v0: hilorl rollout {r:.0f} steps/s, Python {p:.0f} steps/s ({100 * p / r:.1f} % of rollout; "
          f"median of {repeat} x {episodes} episodes, random actions, {statistics.mean(lengths):.1f} steps per episode)")


def bench_vector(repeat, num_envs, steps):
    """Interleaved per repeat: one Env from Python, the pool on 1 thread, the pool on 2 threads.
    Steps per second count environment steps; resets (after each episode) are time in all three."""
    rng = np.random.default_rng(0)
    single = hilorl.make("env.highway")
    pools = {t: hilorl.VectorEnv("env.highway", num_envs, t) for t in (1, 2)}
    rates = {"one": [], 1: [], 2: []}
    for _ in range(repeat):
        actions = rng.uniform(-1, 1, size=(steps, num_envs, 2))
        rates["one"].append(actions.size // 2 / python_steps(single, actions.reshape(-1, 2)))
        for t, vec in pools.items():
            vec.reset(seed=0)
            resets = 0  # the steps that only reset an environment (autoreset) are not steps
            start = time.perf_counter()
            for a in actions:
                _, _, terminated, truncated, _ = vec.step(a)
                resets += int(np.count_nonzero(terminated | truncated))
            rates[t].append((steps * num_envs - resets) / (time.perf_counter() - start))
    o, v1, v2 = (statistics.median(rates[k]) for k in ("one", 1, 2))
    print(f"highway-v0: one Env {o:.0f} steps/s; VectorEnv({num_envs} envs) on 1 thread {v1:.0f} steps/s "
          f"({v1 / o:.2f}x), on 2 threads {v2:.0f} steps/s ({v2 / o:.2f}x; median of {repeat})")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["step", "highway", "vector"])
    ap.add_argument("--repeat", type=int, default=9)
    a = ap.parse_args()
    if a.what == "step":
        bench_step(a.repeat, 50000)
    elif a.what == "highway":
        bench_highway(a.repeat, 200)
    else:
        bench_vector(a.repeat, 16, 2000)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Speed of the native build against the portable one on each of its CPU targets.

  scripts/bench_cpu_targets.py NATIVE_BUILD PORTABLE_BUILD [--rounds 3] [--core 0] [--only BINARY]

Runs the nn / DDPG, DLM and highway benchmarks pinned to one core (taskset), the builds and
targets interleaved within each round (the host's speed drifts), and prints one Markdown table of
the medians over the rounds: CPU time per iteration (steps/s for highway), which other processes
on a shared machine inflate less than wall time. The portable build runs with HILORL_CPU unset
(the best target) and forced to each target; the native build has no choice.
"""
import argparse
import json
import os
import statistics
import subprocess

BENCHES = [
    # (binary, filter, rows: (benchmark name, label, counter or None for CPU time))
    ("bench_ddpg", "BM_Update/256/256/0|BM_Update/64/128/0|BM_Act", [
        ("BM_Update/256/256/0", "DDPG update 256-256, batch 256 (us)", None),
        ("BM_Update/64/128/0", "DDPG update 64-64, batch 128 (us)", None),
        ("BM_Act/256", "DDPG actor 256-256, batch 1 (us)", None),
        ("BM_Act/64", "DDPG actor 64-64, batch 1 (us)", None)]),
    ("bench_planner_dlm", "BM_ForwardSoft/88/7|BM_ForwardHard/88/7|BM_TrainStep/88/7/256|BM_PpoStep/88/7/256", [
        ("BM_ForwardSoft/88/7", "DLM C=88 D=7 soft forward, batch 1 (us)", None),
        ("BM_ForwardHard/88/7", "DLM C=88 D=7 hard forward, batch 1 (us)", None),
        ("BM_TrainStep/88/7/256", "DLM training forward + backward, batch 256 (ms)", None),
        ("BM_PpoStep/88/7/256", "DLM PPO step with critic and Adam, batch 256 (ms)", None)]),
    ("bench_highway", "BM_HighwayV0_Sweep|BM_Default_Sweep", [
        ("BM_HighwayV0_Sweep/min_time:2.000", "highway-v0 env steps/s (50 cars, 1 Hz)", "steps_per_s"),
        ("BM_Default_Sweep/min_time:2.000", "env.highway default steps/s", "steps_per_s")]),
]


def run(build, cpu, binary, flt, core):
    env = dict(os.environ)
    env.pop("HILORL_CPU", None)
    if cpu:
        env["HILORL_CPU"] = cpu
    out = subprocess.run(["taskset", "-c", str(core), os.path.join(build, "bin", binary),
                          "--benchmark_filter=" + flt, "--benchmark_format=json"],
                         env=env, check=True, capture_output=True, text=True).stdout
    return {b["name"]: b for b in json.loads(out)["benchmarks"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("native")
    ap.add_argument("portable")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--core", type=int, default=0)
    ap.add_argument("--only", help="one benchmark binary, e.g. bench_ddpg")
    a = ap.parse_args()
    configs = [("native", a.native, None), ("portable", a.portable, None),
               ("portable, HILORL_CPU=avx2", a.portable, "avx2"),
               ("portable, HILORL_CPU=baseline", a.portable, "baseline")]
    benches = [b for b in BENCHES if not a.only or b[0] == a.only]
    samples = {}
    for _ in range(a.rounds):
        for binary, flt, rows in benches:
            for cname, build, cpu in configs:
                res = run(build, cpu, binary, flt, a.core)
                for name, label, counter in rows:
                    b = res[name]
                    v = b[counter] if counter else b["cpu_time"]
                    samples.setdefault((label, cname), []).append(v)
    print("| workload | " + " | ".join(c[0] for c in configs) + " |")
    print("|---|" + "---|" * len(configs))
    for binary, flt, rows in benches:
        for name, label, counter in rows:
            cells = []
            for cname, _, _ in configs:
                m = statistics.median(samples[(label, cname)])
                cells.append(f"{m / 1000:.1f}k" if counter else f"{m:.3g}")
            print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Distribution-level statistics of the real highway-env, where exact traces cannot match (the
spawning draws of numpy's generator): per configuration and policy (zero / uniform random
actions), over many seeded episodes, the crash rate, the mean episode length, the mean speed of
the traffic (every other car, every policy step), the traffic's lane-change rate (lane index
changes per car per second) and the ego's mean forward speed; each with its standard error.
tests/highway/test_alignment.cpp runs the same episodes' statistics on our simulation (compat
"highway-env") and compares. Usage:

  scripts/highway_distribution.py --highway-env DIR --gymnasium DIR --variant fast --episodes 500 \
      --out tests/highway/traces/distribution_fast.json
"""
import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from highway_traces import VARIANTS, git_commit  # noqa: E402  (the traced configurations)


def episode(env, policy, seed):
    import numpy as np
    u = env.unwrapped
    u.reset(seed=seed)
    rng = np.random.default_rng(10 ** 6 + seed)
    cars = u.road.vehicles
    others = [v for v in cars if v is not u.vehicle]
    lanes = [v.lane_index[2] for v in others]
    steps = changes = 0
    speed_sum = forward_sum = 0.0
    crashed = False
    while True:
        action = [0.0, 0.0] if policy == "zero" else [float(a) for a in rng.uniform(-1, 1, 2)]
        _, _, terminated, truncated, _ = u.step(action)
        steps += 1
        now = [v.lane_index[2] for v in others]
        changes += sum(a != b for a, b in zip(lanes, now))
        lanes = now
        speed_sum += sum(v.speed for v in others) / len(others)
        forward_sum += u.vehicle.speed * math.cos(u.vehicle.heading)
        crashed = crashed or bool(u.vehicle.crashed)
        if terminated or truncated:
            break
    seconds = steps / u.config["policy_frequency"]
    return {"crashed": float(crashed), "length": float(steps), "traffic_speed": speed_sum / steps,
            "lane_change_rate": changes / (len(others) * seconds), "ego_forward_speed": forward_sum / steps}


def summary(values):
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in values) / (n - 1)) if n > 1 else 0.0
    return {"mean": mean, "sd": sd, "se": sd / math.sqrt(n)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--highway-env", required=True)
    ap.add_argument("--gymnasium", required=True)
    ap.add_argument("--highway-env-commit")
    ap.add_argument("--variant", choices=sorted(VARIANTS), required=True)
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--policies", default="zero,random", help="comma-separated: zero, random")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    sys.path[:0] = [args.highway_env, args.gymnasium]
    import gymnasium
    import highway_env  # noqa: F401

    spec = VARIANTS[args.variant]
    env = gymnasium.make(spec["env"], config=spec["highway_env"])
    result = {"generator": "scripts/highway_distribution.py", "variant": args.variant,
              "highway_env_commit": args.highway_env_commit or git_commit(args.highway_env),
              "config": {"highway_env": dict(spec["highway_env"], env=spec["env"]), "ours": spec["ours"]},
              "episodes": args.episodes, "policies": {}}
    policies = args.policies.split(",")
    for policy in policies:
        if policy not in ("zero", "random"):
            sys.exit(f"--policies: unknown policy {policy!r} (zero, random)")
    for policy in policies:
        rows = [episode(env, policy, seed) for seed in range(args.episodes)]
        result["policies"][policy] = {key: summary([r[key] for r in rows]) for key in rows[0]}
        print(policy, json.dumps(result["policies"][policy]), flush=True)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()

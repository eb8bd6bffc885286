#!/usr/bin/env python3
"""Golden traces of the real highway-env, for the alignment tests in tests/highway.

Runs highway-env (a source checkout of Farama-Foundation/HighwayEnv and of Gymnasium, put on
sys.path; numpy, pandas and pygame from the system) with continuous actions and writes one JSON
file per episode:

  config    the highway-env configuration and ours (the env.highway keys that reproduce it)
  scene     every car at reset: lane, position, heading, speed, target lane and speed, IDM
            exponent, MOBIL timer, lane changes / collision checks on
  steps     per policy step: the action; the decision each car took in the step's first frame
            (acceleration, steering, target lane; the state it decided on is the scene or the
            previous step's); after the step every car's state, the Kinematics observation, the relational observation
            (the paper's layout, computed here from highway-env's own neighbour search), the
            reward, crashed / terminated / truncated
  checks    highway-env's rectangle tests (the ones past its distance pre-check): both cars, the
            frame's displacements and the result (intersecting, will intersect, translation)

and a manifest (commit of both checkouts, versions, what each trace is). Deterministic: the same
seeds give the same files. Usage:

  scripts/highway_traces.py --highway-env DIR --gymnasium DIR --out tests/highway/traces
"""
import argparse
import json
import math
import os
import subprocess
import sys

def num(x):
    """A float written in full (JSON's shortest round-trip form): the tests restart from these
    states, and MOBIL's timer decides on `1.0 < timer` where a rounded 1.0 would flip it."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite value {x} in a trace")
    return x


def git_commit(path):
    try:
        return subprocess.run(["git", "-C", path, "rev-parse", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


# The configurations traced: highway-v0 and highway-fast-v0 with continuous actions, as the issue
# that compares the two implementations ran them (offroad_terminal false, 1 Hz policy).
VARIANTS = {
    "v0": {
        "env": "highway-v0",
        "highway_env": {"action": {"type": "ContinuousAction"}, "policy_frequency": 1, "duration": 40,
                        "offroad_terminal": False},
        "ours": {"compat": "highway-env", "observation": "kinematics", "lanes_count": 4, "vehicles_count": 50,
                 "simulation_frequency": 15, "policy_frequency": 1, "duration": 40, "offroad_terminal": False,
                 "other_vehicles_check_collisions": True, "ego_speed_range": [-40, 40], "ego_spacing": 2},
    },
    "fast": {
        "env": "highway-fast-v0",
        "highway_env": {"action": {"type": "ContinuousAction"}, "policy_frequency": 1, "offroad_terminal": False},
        "ours": {"compat": "highway-env", "observation": "kinematics", "lanes_count": 3, "vehicles_count": 20,
                 "simulation_frequency": 5, "policy_frequency": 1, "duration": 30, "offroad_terminal": False,
                 "other_vehicles_check_collisions": False, "ego_speed_range": [-40, 40], "ego_spacing": 1.5},
    },
}


class Policy:
    """Actions for a trace: zero, uniform random, or a lane keeper that changes lanes now and then."""

    def __init__(self, kind, seed, road, lanes):
        import numpy as np
        self.kind, self.rng, self.road, self.lanes = kind, np.random.default_rng(seed), road, lanes
        self.target = None

    def __call__(self, ego, step):
        if self.kind == "zero":
            return [0.0, 0.0]
        if self.kind == "random":
            return [float(a) for a in self.rng.uniform(-1, 1, 2)]
        # keeper: a heading controller over the 1 s hold that steers towards a target lane's
        # centre; a new target lane every 8 s, a random acceleration in [-0.4, 0.4] each step,
        # less 0.6 behind a close car.
        lane_w = 4.0
        if self.target is None or step % 8 == 0:
            here = int(round(ego.position[1] / lane_w))
            self.target = int(min(max(here + self.rng.integers(-1, 2), 0), self.lanes - 1))
        err = ego.position[1] - self.target * lane_w
        # brake behind a close car in the target lane (otherwise a random acceleration)
        front, _ = self.road.neighbour_vehicles(ego, ("0", "1", self.target))
        close = front is not None and front.position[0] - ego.position[0] < 10 + 1.2 * ego.speed
        want = max(min(-0.12 * err, 0.12), -0.12)
        v = max(abs(ego.speed), 1.0)
        beta = math.asin(max(min((want - ego.heading) * 2.5 / v, 1.0), -1.0))
        steering = math.atan(2 * math.tan(beta))
        acc = float(self.rng.uniform(-0.4, 0.4)) - (0.6 if close else 0.0)
        return [acc, max(min(steering / (math.pi / 4), 1.0), -1.0)]


def car_state(v):
    """x, y, heading, speed, crashed, lane, target lane, MOBIL timer (0 for the ego)."""
    target = v.target_lane_index[2] if hasattr(v, "target_lane_index") else v.lane_index[2]
    return [num(v.position[0]), num(v.position[1]), num(v.heading), num(v.speed), int(bool(v.crashed)),
            int(v.lane_index[2]), int(target), num(getattr(v, "timer", 0.0))]


def relational(env, ego, start_lane):
    """The paper's relational observation (envs/highway/README.md) from highway-env's state, with
    highway-env's neighbour search: ahead / behind in every lane the ego counts in (on the lane
    with the 1 m margin), left / right the nearer of front and rear in the side lanes."""
    road, net = env.road, env.road.network
    lanes, lane_w, x_unit, rng = env.config["lanes_count"], 4.0, 5.0, env.PERCEPTION_DISTANCE
    xr = rng / x_unit
    clip = lambda x, lo, hi: min(max(x, lo), hi)
    ex, ey = ego.position
    evx, evy = ego.speed * math.cos(ego.heading), ego.speed * math.sin(ego.heading)
    l_ego = ego.lane_index[2]
    counted = [lane for lane in range(lanes) if net.get_lane(("0", "1", lane)).on_lane(ego.position, margin=1)]

    def pick(cands, ahead):
        cands = [c for c in cands if c is not None]
        if not cands:
            return None
        return min(cands, key=lambda c: c.position[0]) if ahead else max(cands, key=lambda c: c.position[0])

    def nearest(lane):
        f, r = road.neighbour_vehicles(ego, ("0", "1", lane))
        if f is None or r is None:
            return f if r is None else r
        return f if abs(f.position[0] - ex) <= abs(r.position[0] - ex) else r

    def row(c, phantom_x, phantom_dy):
        if c is not None and abs(c.position[0] - ex) <= rng:
            return [1, clip((c.position[0] - ex) / x_unit, -xr, xr), c.position[1],
                    clip(c.speed * math.cos(c.heading), -40, 40), clip(c.speed * math.sin(c.heading), -40, 40)]
        return [0, phantom_x, ey + phantom_dy, clip(evx, -40, 40), clip(evy, -40, 40)]

    out = [1, 0, ey, clip(evx, -40, 40), clip(evy, -40, 40)]
    out += row(pick([road.neighbour_vehicles(ego, ("0", "1", l))[0] for l in counted], True), xr, 0)
    out += row(pick([road.neighbour_vehicles(ego, ("0", "1", l))[1] for l in counted], False), -xr, 0)
    out += row(nearest(l_ego - 1) if l_ego > 0 else None, xr, -lane_w)
    out += row(nearest(l_ego + 1) if l_ego + 1 < lanes else None, xr, lane_w)
    wrapped = ego.heading - 2 * math.pi * math.floor((ego.heading + math.pi) / (2 * math.pi))
    out += [ey / lane_w, start_lane, wrapped, ey - l_ego * lane_w, int(l_ego > 0), int(l_ego < lanes - 1)]
    return [num(x) for x in out]


def run(variant, policy_kind, seed, max_checks):
    import gymnasium
    import highway_env  # noqa: F401  (registers the environments)
    from highway_env.vehicle import objects

    spec = VARIANTS[variant]
    env = gymnasium.make(spec["env"], config=spec["highway_env"])
    u = env.unwrapped
    u.reset(seed=seed)
    road, ego = u.road, u.vehicle
    cars = road.vehicles
    index = {id(v): i for i, v in enumerate(cars)}
    start_lane = ego.lane_index[2]

    scene = []
    for i, v in enumerate(cars):
        scene.append({
            "ego": int(v is ego), "lane": int(v.lane_index[2]), "x": num(v.position[0]), "y": num(v.position[1]),
            "heading": num(v.heading), "speed": num(v.speed),
            "target_lane": int(v.target_lane_index[2]) if hasattr(v, "target_lane_index") else int(v.lane_index[2]),
            "target_speed": num(getattr(v, "target_speed", 0.0)), "delta": num(getattr(v, "DELTA", 0.0)),
            "timer": num(getattr(v, "timer", 0.0)), "enable_lane_change": int(getattr(v, "enable_lane_change", False)),
            "check_collisions": int(v.check_collisions)})

    # Record the decisions of each policy step's first frame (road.act runs once per frame).
    decisions, frame = [], [0]
    frames_per_step = int(u.config["simulation_frequency"] // u.config["policy_frequency"])
    orig_act = road.act

    def act():
        orig_act()
        if frame[0] % frames_per_step == 0:
            decisions.append([[num(v.action["acceleration"]), num(v.action["steering"]),
                               int(v.target_lane_index[2]) if hasattr(v, "target_lane_index") else int(v.lane_index[2])]
                              for v in cars])
        frame[0] += 1
    road.act = act

    # Record highway-env's rectangle tests (past the distance pre-check): every hit, and the first
    # `max_checks` misses.
    checks, misses = [], [0]
    orig_colliding = objects.RoadObject._is_colliding
    diag = math.hypot(5.0, 2.0)

    def colliding(self, other, dt):
        res = orig_colliding(self, other, dt)
        if id(self) in index and id(other) in index and \
                math.dist(other.position, self.position) <= diag + self.speed * dt:
            hit = bool(res[0] or res[1])
            if hit or misses[0] < max_checks:
                misses[0] += not hit
                checks.append({"frame": frame[0] - 1, "a": index[id(self)], "b": index[id(other)],
                               "state_a": [num(self.position[0]), num(self.position[1]), num(self.heading), num(self.speed)],
                               "state_b": [num(other.position[0]), num(other.position[1]), num(other.heading), num(other.speed)],
                               "dt": num(dt), "intersecting": int(bool(res[0])), "will_intersect": int(bool(res[1])),
                               "translation": [num(res[2][0]), num(res[2][1])] if res[1] else [0, 0]})
        return res
    objects.RoadObject._is_colliding = colliding

    policy = Policy(policy_kind, seed, road, u.config["lanes_count"])
    steps = []
    try:
        for k in range(10 ** 6):
            action = policy(ego, k)
            obs, reward, terminated, truncated, _ = u.step(action)
            steps.append({
                "action": [num(a) for a in action], "decision": decisions[k],
                "after": [car_state(v) for v in cars], "obs_kinematics": [num(x) for x in obs.reshape(-1)],
                "obs_relational": relational(u, ego, start_lane), "reward": num(reward),
                "crashed": int(bool(ego.crashed)), "on_road": int(bool(ego.on_road)),
                "terminated": int(bool(terminated)), "truncated": int(bool(truncated))})
            if terminated or truncated:
                break
    finally:
        objects.RoadObject._is_colliding = orig_colliding
    env.close()
    return {"variant": variant, "policy": policy_kind, "seed": seed,
            "config": {"highway_env": dict(spec["highway_env"], env=spec["env"]), "ours": spec["ours"]},
            "frames_per_step": frames_per_step, "dt": num(1.0 / u.config["simulation_frequency"]),
            "scene": scene, "steps": steps, "checks": checks}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--highway-env", required=True, help="source checkout of HighwayEnv (holds highway_env/)")
    ap.add_argument("--gymnasium", required=True, help="source checkout of Gymnasium (holds gymnasium/)")
    ap.add_argument("--highway-env-commit", help="the checkout's commit, when it is not a git work tree")
    ap.add_argument("--gymnasium-commit", help="the checkout's commit, when it is not a git work tree")
    ap.add_argument("--out", required=True, help="directory for the traces and manifest.json")
    ap.add_argument("--seeds", type=int, default=4, help="episodes per (variant, policy)")
    ap.add_argument("--max-checks", type=int, default=30, help="rectangle-test misses kept per trace")
    args = ap.parse_args()
    for name, path, sub in (("--highway-env", args.highway_env, "highway_env"), ("--gymnasium", args.gymnasium, "gymnasium")):
        if not os.path.isdir(os.path.join(path, sub)):
            sys.exit(f"{name} {path}: no {sub}/ directory there")
    sys.path[:0] = [args.highway_env, args.gymnasium]
    import numpy
    os.makedirs(args.out, exist_ok=True)
    files = []
    for variant in VARIANTS:
        for policy in ("zero", "random", "keeper"):
            for seed in range(args.seeds):
                trace = run(variant, policy, seed, args.max_checks)
                name = f"{variant}_{policy}_{seed}.json"
                with open(os.path.join(args.out, name), "w") as f:
                    json.dump(trace, f, separators=(",", ":"))
                    f.write("\n")
                last = trace["steps"][-1]
                files.append({"file": name, "steps": len(trace["steps"]), "crashed": last["crashed"]})
                print(f"{name}: {len(trace['steps'])} steps, crashed {last['crashed']}, "
                      f"{len(trace['checks'])} rectangle tests")
    manifest = {
        "generator": "scripts/highway_traces.py",
        "highway_env_commit": args.highway_env_commit or git_commit(args.highway_env),
        "gymnasium_commit": args.gymnasium_commit or git_commit(args.gymnasium),
        "python": sys.version.split()[0], "numpy": numpy.__version__, "traces": files}
    with open(os.path.join(args.out, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()

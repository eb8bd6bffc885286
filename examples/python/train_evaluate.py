"""Train HiLoRL on env.waypoints from Python with a predicate written in Python, then evaluate the
run on held-out episodes, synthesise its automaton and write its report.
Usage: python3 train_evaluate.py [RUN_DIR]"""
import sys

import numpy as np

import hilorl


class NearA:
    """One predicate over the observation: the point is within `margin` of waypoint A."""
    def __init__(self, margin=0.3): self.margin = margin
    def bind(self, space): self.i = space.names.index("d_a")
    def count(self): return 1
    def describe(self, i): return "near_a", f"d_a < {self.margin}", [self.i]
    def evaluate(self, obs): return (obs[:, self.i:self.i + 1] < self.margin).astype(np.float64)


hilorl.register_predicates("predicates.near_a", NearA, "the point is near waypoint A", {"margin": 0.3})
config = {"predicates+": [{"id": "predicates.near_a", "config": {"margin": 0.25}}]}
run = hilorl.train(config, env="env.waypoints", seed=0, out=sys.argv[1] if len(sys.argv) > 1 else "runs/py-waypoints",
                   progress=lambda stage, epoch, epochs, steps, success: print(f"{stage} {epoch}/{epochs}: {success:.2f}"))
print("success:", run.result["metrics"]["success"]["mean"])
held_out = hilorl.Run(run.dir).evaluate(200)
print("held-out success:", held_out["metrics"]["success"]["mean"])
automaton = run.automaton()
print(f"automaton: {len(automaton['states'])} states, {len(automaton['transitions'])} transitions")
print("report:", run.report())

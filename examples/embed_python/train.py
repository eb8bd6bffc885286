"""Train briefly on env.waypoints, evaluate, and write the automaton, from Python.

Usage: python3 train.py PATH/TO/libhilorl.so OUT_DIR
"""
import sys

from hilorl import Runtime

rt = Runtime(sys.argv[1])
small = {"pretrain": {"steps": 1500, "eval_every": 500}, "planner_training": {"epochs": 3},
         "joint": {"epochs": 1}, "eval": {"episodes": 10}}
trainer = rt.trainer("env.waypoints", sys.argv[2], config=small)
calls = []
evaluation = trainer.run(progress=lambda stage, epoch, epochs, steps, success: calls.append(stage))
print("evaluation: success", evaluation["metrics"]["success"]["mean"], "over", evaluation["episodes"], "episodes")
automaton = trainer.synthesise(traces=200, replay_episodes=20)
print("automaton:", automaton["states"], "states,", len(automaton["files"]), "files")
print("progress callbacks:", len(calls))
trainer.close()
rt.close()

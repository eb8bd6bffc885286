"""Training from Python: the same numbers as `hilorl train`, runs, and predicates written in Python."""
import json
import os
import subprocess

import numpy as np
import pytest

import hilorl
from conftest import cli

# A tiny waypoints run (about a second): every stage, evaluation on 10 episodes.
TINY = {"pretrain": {"steps": 1500, "eval_every": 500}, "planner_training": {"epochs": 3}, "joint": {"epochs": 1},
        "eval": {"episodes": 10}, "automaton": {"traces": 40, "replay_episodes": 10}}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("runs")
    (base / "tiny.json").write_text(json.dumps(TINY))
    subprocess.run([cli(), "train", "--env", "env.waypoints", "--config", str(base / "tiny.json"), "--seed", "3",
                    "--out", str(base / "cli")], check=True, capture_output=True)
    progress = []
    run = hilorl.train(TINY, env="env.waypoints", seed=3, out=base / "py",
                       progress=lambda *a: progress.append(a))
    return base, run, progress


def test_train_gives_the_numbers_of_the_command_line(runs):
    base, run, _ = runs
    with open(base / "cli" / "eval.json") as f:
        cli_eval = json.load(f)
    with open(base / "py" / "eval.json") as f:
        py_eval = json.load(f)
    for report in (cli_eval, py_eval, run.result):
        report.pop("seconds", None)
        report.pop("steps_per_second", None)
    assert run.result == py_eval
    assert py_eval == cli_eval
    assert (base / "py" / "metrics.csv").read_text() == (base / "cli" / "metrics.csv").read_text()


def test_progress_is_reported_per_epoch(runs):
    _, run, progress = runs
    stages = [p[0] for p in progress]
    assert any(s.startswith("pretrain") for s in stages) and "planner" in stages and "joint" in stages
    assert all(isinstance(e, int) and isinstance(n, int) and 0 <= s <= 1 for _, e, n, _, s in progress)


def test_a_run_directory_evaluates_synthesises_and_reports(runs):
    base, run, _ = runs
    opened = hilorl.Run(base / "py")
    assert opened.config == run.config and opened.config["seed"] == 3
    assert opened.result["metrics"] == run.result["metrics"]
    e1, e2 = opened.evaluate(4), run.evaluate(4)
    assert e1["episodes"] == 4 and e1["metrics"] == e2["metrics"]
    automaton = opened.automaton()
    assert automaton["traces"] == TINY["automaton"]["traces"] and "states" in automaton and "transitions" in automaton
    assert os.path.isfile(base / "py" / "automaton" / "automaton.json")
    report = opened.report(frames=2)
    assert report.endswith("report.html") and "<html" in open(report).read()
    with pytest.raises(hilorl.InvalidArgumentError, match="episodes must be an integer of at least 1"):
        opened.evaluate(0)


def test_bad_training_input(tmp_path):
    with pytest.raises(hilorl.InvalidArgumentError, match=r"unknown config key '.*planner_trainin' \(did you mean 'planner_training'\?\)"):
        hilorl.train({"planner_trainin": {}}, env="env.waypoints", out=tmp_path / "a")
    with pytest.raises(hilorl.InvalidArgumentError, match=r"ppo.gamma' is 7, outside its allowed range"):
        hilorl.train({"ppo": {"gamma": 7}}, env="env.waypoints", out=tmp_path / "b")
    with pytest.raises(hilorl.InvalidArgumentError, match="run directory"):
        hilorl.Run(tmp_path / "nothing-here")


def test_an_exception_in_progress_stops_the_run_and_resume_finishes_it(tmp_path, runs):
    def stop(stage, epoch, epochs, steps, success):
        if stage == "planner":
            raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        hilorl.train(TINY, env="env.waypoints", seed=3, out=tmp_path / "stopped", progress=stop)
    assert os.path.isfile(tmp_path / "stopped" / "checkpoint.bin")
    assert not os.path.isfile(tmp_path / "stopped" / "eval.json")
    resumed = hilorl.train(TINY, env="env.waypoints", seed=3, out=tmp_path / "stopped", resume=True)
    _, uninterrupted, _ = runs
    assert resumed.result["metrics"] == uninterrupted.result["metrics"]


class NearA:
    """One predicate: the point is within `margin` of waypoint A."""
    instances = 0
    rows = 0

    def __init__(self, margin=0.3):
        self.margin = margin
        NearA.instances += 1

    def bind(self, space):
        self.i = space.names.index("d_a")

    def count(self):
        return 1

    def describe(self, i):
        return "near_a", f"d_a < {self.margin}", [self.i]

    def evaluate(self, obs):
        NearA.rows += obs.shape[0]
        return (obs[:, self.i:self.i + 1] < self.margin).astype(np.float64)


hilorl.register_predicates("predicates.py_near_a", NearA, "the point is near A", {"margin": 0.3},
                           {"margin": "how near"})


def test_a_python_predicate_is_a_component_like_any_plugin(tmp_path):
    c = hilorl.component("predicates.py_near_a")
    assert c["kind"] == "predicates" and c["file"] == "in-process:python:predicates.py_near_a"
    assert c["default_config"] == {"margin": 0.3} and c["config_docs"] == {"margin": "how near"}
    assert "predicates.py_near_a" in [p["id"] for p in hilorl.plugins()]
    with pytest.raises(hilorl.InvalidArgumentError, match="'python:predicates.py_near_a' is already registered"):
        hilorl.register_predicates("predicates.py_near_a", NearA)
    with pytest.raises(hilorl.InvalidArgumentError, match="the class has no method 'count'"):
        hilorl.register_predicates("predicates.py_broken", object)


def test_training_uses_a_python_predicate(tmp_path):
    NearA.rows = 0
    cfg = dict(TINY, **{"predicates+": [{"id": "predicates.py_near_a", "config": {"margin": 0.25}}]})
    run = hilorl.train(cfg, env="env.waypoints", out=tmp_path / "pyp")
    assert NearA.rows > 1000  # evaluated on the planner's observations
    assert {"id": "predicates.py_near_a", "config": {"margin": 0.25}} in run.config["predicates"]
    assert 0.0 <= run.result["metrics"]["success"]["mean"] <= 1.0
    # the planner's inputs include it: its formulas name the predicate's text
    assert "d_a < 0.25" in json.dumps(run.automaton()["focused"])
    # a second run with the same seed gives the same numbers (the Python predicate is deterministic)
    again = hilorl.train(cfg, env="env.waypoints", out=tmp_path / "pyp2")
    assert again.result["metrics"] == run.result["metrics"]


class Faulty(NearA):
    def evaluate(self, obs):
        raise ValueError("cannot evaluate this")


class OutOfRange(NearA):
    def evaluate(self, obs):
        return np.full((obs.shape[0], 1), 2.0)


class Unstable(NearA):
    """Depends on how many rows it has seen: a batch differs from its rows one at a time."""
    def evaluate(self, obs):
        NearA.rows += obs.shape[0]
        return np.full((obs.shape[0], 1), float(NearA.rows % 2))


hilorl.register_predicates("predicates.py_faulty", Faulty)
hilorl.register_predicates("predicates.py_out_of_range", OutOfRange)
hilorl.register_predicates("predicates.py_unstable", Unstable)


def test_the_conformance_kit_checks_python_predicates():
    report = hilorl.check_component("predicates.py_near_a", seed=5, env="env.waypoints")
    assert report["ok"], report
    assert [r["check"] for r in report["results"]] == ["predicates.count", "predicates.describe", "predicates.range",
                                                       "predicates.batch"]
    assert all(r["status"] == "pass" for r in report["results"])
    bad = {r["check"]: r for r in hilorl.check_component("predicates.py_out_of_range", env="env.waypoints")["results"]}
    assert bad["predicates.range"]["status"] == "fail" and "2" in bad["predicates.range"]["reason"]
    unstable = hilorl.check_component("predicates.py_unstable", env="env.waypoints")
    assert not unstable["ok"]
    assert {r["check"]: r["status"] for r in unstable["results"]}["predicates.batch"] == "fail"
    with pytest.raises(hilorl.InvalidArgumentError, match="only predicate generators, policies and planners"):
        hilorl.check_component("env.waypoints")


@pytest.mark.parametrize("component,message", [
    ("predicates.py_faulty", r"predicates\.py_faulty: evaluate failed \(status 7\): evaluate: ValueError: cannot evaluate this"),
    ("predicates.py_out_of_range", r"predicates\.py_out_of_range: evaluate returned predicate 0 \(near_a\) = 2, outside \[0, 1\]"),
])
def test_a_failing_python_predicate_stops_training_with_its_error(tmp_path, component, message):
    cfg = dict(TINY, **{"predicates+": [{"id": component}]})
    with pytest.raises(hilorl.Error, match=message):
        hilorl.train(cfg, env="env.waypoints", out=tmp_path / "bad")

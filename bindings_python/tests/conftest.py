"""The tests import the package from the build tree (PYTHONPATH set by ctest) or the installed one."""
import os

import numpy as np
import pytest

import hilorl

ENV_IDS = sorted(c["id"] for c in hilorl.plugins() if c["kind"] == "env")


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def scripted_waypoints(obs):
    """Drive to A, then to B (env.waypoints without the key): reaches B within the step limit."""
    names = ["x", "y", "dx_a", "dy_a", "d_a", "dx_b", "dy_b", "d_b", "visited_a"]
    o = dict(zip(names, obs))
    dx, dy = (o["dx_b"], o["dy_b"]) if o["visited_a"] > 0.5 else (o["dx_a"], o["dy_a"])
    n = max(abs(dx), abs(dy), 1e-9)
    return np.array([dx / n, dy / n])


def cli():
    path = os.environ.get("HILORL_CLI")
    if not path:
        pytest.fail("HILORL_CLI (the hilorl binary) is not set; ctest sets it")
    return path

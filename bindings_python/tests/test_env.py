"""Gymnasium's environment contract, seeding, terminated vs truncated, and bad input."""
import math

import numpy as np
import pytest

import hilorl
from conftest import ENV_IDS, scripted_waypoints


def test_every_shipped_environment_is_there():
    assert {"env.highway", "env.waypoints", "env.fetch_bullet", "env.fetch_ode", "env.reach", "env.pendulum"} <= set(ENV_IDS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reset_and_step_types_shapes_and_spaces(env_id, rng):
    env = hilorl.make(env_id)
    obs_space, act_space = env.observation_space, env.action_space
    assert obs_space.dtype == np.float64 and act_space.dtype == np.float64
    assert len(obs_space.names) == obs_space.shape[0] and len(act_space.names) == act_space.shape[0]
    assert np.all(np.isfinite(act_space.low)) and np.all(np.isfinite(act_space.high))
    obs, info = env.reset(seed=3)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float64 and obs.shape == obs_space.shape
    assert isinstance(info, dict) and info["seed"] == 3
    assert obs_space.contains(obs)
    ended = 0
    for _ in range(2 * env.max_episode_steps + 2):
        action = rng.uniform(act_space.low, act_space.high)
        obs, reward, terminated, truncated, info = env.step(action)
        assert isinstance(obs, np.ndarray) and obs.shape == obs_space.shape
        assert type(reward) is float and math.isfinite(reward)
        assert type(terminated) is bool and type(truncated) is bool
        assert isinstance(info, dict)
        assert obs_space.contains(obs), f"{env_id}: observation outside its space: {obs}"
        if terminated or truncated:
            ended += 1
            assert set(info) == set(env.metric_names)  # the episode's metrics come with its last step
            obs, info = env.reset()
            assert obs_space.contains(obs)
        else:
            assert info == {}
    assert ended >= 1
    env.close()


@pytest.mark.parametrize("env_id", ["env.highway", "env.waypoints", "env.fetch_bullet"])
def test_the_same_seed_gives_the_same_episodes(env_id, rng):
    actions = rng.uniform(-1, 1, size=(150, hilorl.make(env_id).action_space.shape[0]))

    def trajectory(env, seed):
        out = []
        obs, _ = env.reset(seed=seed)
        for episode in range(3):  # a seeded episode, then two from the stream it seeds
            out.append(obs)
            for a in actions:
                obs, r, term, trunc, _ = env.step(a)
                out.append(np.append(obs, r))
                if term or trunc:
                    break
            obs, info = env.reset()
            out.append(np.array([float(info["seed"])]))
        return np.concatenate(out)

    a, b = hilorl.make(env_id), hilorl.make(env_id)
    assert np.array_equal(trajectory(a, 11), trajectory(b, 11))
    assert np.array_equal(trajectory(a, 11), trajectory(a, 11))  # re-seeding the same instance
    assert not np.array_equal(trajectory(a, 11), trajectory(a, 12))


def test_unseeded_reset_before_any_seed_differs_between_environments():
    a, b = hilorl.make("env.highway"), hilorl.make("env.highway")
    assert a.reset()[1]["seed"] != b.reset()[1]["seed"]


def test_seeds_are_the_command_lines():
    """reset(seed=s) is the episode `hilorl rollout --seed s` and the C API's reset(s) start."""
    env = hilorl.make("env.waypoints")
    o1, _ = env.reset(seed=5)
    env.reset(seed=6)
    o2, _ = env.reset(seed=5)
    assert np.array_equal(o1, o2)


def test_terminated_on_success_truncated_at_the_step_limit():
    env = hilorl.make("env.waypoints")
    obs, _ = env.reset(seed=0)
    for step in range(env.max_episode_steps):
        obs, r, terminated, truncated, info = env.step(scripted_waypoints(obs))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["success"] == 1.0

    env = hilorl.make("env.waypoints", max_steps=7)
    env.reset(seed=0)
    for step in range(7):
        _, _, terminated, truncated, info = env.step(np.zeros(2))
    assert truncated and not terminated and info["steps"] == 7 and info["success"] == 0.0
    with pytest.raises(hilorl.StateError, match="step"):
        env.step(np.zeros(2))


def test_metrics_skills_predicates_render_and_state():
    env = hilorl.make("env.waypoints")
    obs, _ = env.reset(seed=2)
    assert env.metrics()["steps"] == 0.0
    assert [s[0] for s in env.skills] == ["go_to_a", "go_to_b"]
    preds = env.predicates(obs)
    assert preds and all(0.0 <= v <= 1.0 and ident and text for v, ident, text in preds)
    assert env.render() is None and env.render_svg().startswith("<svg")
    assert hilorl.make("env.waypoints", render_mode="svg").render().startswith("<svg")
    assert hilorl.make("env.pendulum").metadata["render_modes"] == []
    with pytest.raises(hilorl.UnsupportedError, match="env.pendulum: render: the environment cannot render"):
        hilorl.make("env.pendulum").render_svg()
    env.step(np.array([0.3, 0.2]))
    state = env.save()
    after = env.step(np.array([0.5, -0.5]))[0]
    other = hilorl.make("env.waypoints")
    other.restore(state)
    assert np.array_equal(other.step(np.array([0.5, -0.5]))[0], after)
    with pytest.raises(hilorl.CorruptError, match="restore"):
        other.restore(state[:-3])


def test_the_config_is_resolved_and_checked():
    env = hilorl.make("env.highway", vehicles_count=20)
    assert env.config["vehicles_count"] == 20 and "lanes_count" in env.config
    assert hilorl.component("env.highway")["default_config"]["vehicles_count"] == 50


def test_spaces_sample_inside_themselves():
    env = hilorl.make("env.highway")
    env.action_space.seed(0)
    for _ in range(20):
        assert env.action_space.contains(env.action_space.sample())


# ---------------------------------------------------------------- bad input: clear, no crash

def test_unknown_environment_id():
    with pytest.raises(hilorl.InvalidArgumentError, match=r"no env component with id 'env\.nope' is loaded \(loaded: .*env\.highway") as e:
        hilorl.make("env.nope")
    assert e.value.status == 1 and e.value.status_name == "invalid_argument"
    assert isinstance(e.value, ValueError) and isinstance(e.value, hilorl.Error)


def test_bad_config_key_and_value():
    with pytest.raises(hilorl.InvalidArgumentError, match=r"unknown config key 'env\.waypoints\.radus' \(did you mean 'radius'\?\)"):
        hilorl.make("env.waypoints", radus=0.1)
    with pytest.raises(hilorl.InvalidArgumentError, match="radius"):
        hilorl.make("env.waypoints", radius=3.0)
    with pytest.raises(hilorl.InvalidArgumentError, match="not JSON-serialisable"):
        hilorl.make("env.waypoints", radius=object())


def test_wrong_action_shape_type_and_nan():
    env = hilorl.make("env.waypoints")
    env.reset(seed=0)
    with pytest.raises(hilorl.InvalidArgumentError, match=r"env\.waypoints: step: the action has shape \(3,\), expected \(2,\)"):
        env.step(np.zeros(3))
    with pytest.raises(hilorl.InvalidArgumentError, match=r"shape \(1,2\), expected \(2,\)"):
        env.step(np.zeros((1, 2)))
    with pytest.raises(hilorl.InvalidArgumentError, match="not an array of numbers"):
        env.step("left")
    with pytest.raises(hilorl.NumericError, match=r"action\[1 \(vy\)\] is NaN, not a finite number") as e:
        env.step(np.array([0.0, np.nan]))
    assert e.value.status_name == "numeric"
    with pytest.raises(hilorl.NumericError, match=r"action\[0 \(vx\)\] is infinite"):
        env.step([np.inf, 0.0])
    # the refused steps left the episode as it was: it goes on
    obs, *_ = env.step([0.1, 0.1])
    assert env.metrics()["steps"] == 1.0


def test_bad_seeds_and_calls_after_close():
    env = hilorl.make("env.waypoints")
    for seed in (-1, 2 ** 64, 1.5, "7", True):
        with pytest.raises(hilorl.InvalidArgumentError, match=r"seed must be None or an integer in \[0, 2\*\*64\)"):
            env.reset(seed=seed)
    env.reset(seed=2 ** 64 - 1)
    with pytest.raises(hilorl.InvalidArgumentError, match="no options"):
        env.reset(options={"x": 1})
    env.close()
    with pytest.raises(hilorl.StateError, match="closed"):
        env.reset(seed=0)


def test_render_mode_that_is_not_available():
    if "rgb_array" in hilorl.make("env.waypoints").metadata["render_modes"]:
        assert hilorl.make("env.waypoints", render_mode="rgb_array").reset(seed=0) is not None
    else:
        with pytest.raises(hilorl.UnsupportedError, match="render_mode 'rgb_array' is not available"):
            hilorl.make("env.waypoints", render_mode="rgb_array")
    with pytest.raises(hilorl.UnsupportedError, match="render_mode 'human'"):
        hilorl.make("env.waypoints", render_mode="human")


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env_when_gymnasium_is_installed(env_id):
    gymnasium = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env
    check_env(hilorl.make(env_id), skip_render_check=False)
    if hilorl.make(env_id).metadata["render_modes"]:
        check_env(hilorl.make(env_id, render_mode="svg"), skip_render_check=False)
    env = gymnasium.make(hilorl.gym_id(env_id))
    check_env(env.unwrapped)
    env.reset(seed=0)
    env.step(env.action_space.sample())

"""The vectorised pool: the same trajectories as single environments, Gymnasium's autoreset."""
import numpy as np
import pytest

import hilorl


def singles_rollout(env_id, n, seed, actions, **config):
    """What VectorEnv must give: n Envs seeded seed + i, each reset (unseeded) on the step after
    its episode ended, with reward 0 and no termination on that step."""
    envs = [hilorl.make(env_id, **config) for _ in range(n)]
    obs = np.stack([e.reset(seed=seed + i)[0] for i, e in enumerate(envs)])
    ended = [False] * n
    out = [obs]
    for a in actions:
        o, r = np.empty_like(obs), np.zeros(n)
        te, tr = np.zeros(n, bool), np.zeros(n, bool)
        for i, e in enumerate(envs):
            if ended[i]:
                o[i], _ = e.reset()
                ended[i] = False
            else:
                o[i], r[i], te[i], tr[i], _ = e.step(a[i])
                ended[i] = te[i] or tr[i]
        out.append((o, r, te, tr))
    return out


def vector_rollout(vec, seed, actions):
    obs, info = vec.reset(seed=seed)
    out = [obs]
    for a in actions:
        o, r, te, tr, _ = vec.step(a)
        out.append((o, r, te, tr))
    return out


def same(a, b):
    assert np.array_equal(a[0], b[0])
    for (o1, r1, te1, tr1), (o2, r2, te2, tr2) in zip(a[1:], b[1:]):
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
        assert np.array_equal(te1, te2) and np.array_equal(tr1, tr2)


@pytest.mark.parametrize("env_id,threads", [("env.waypoints", 2), ("env.highway", 2), ("env.highway", 1)])
def test_the_pool_steps_exactly_like_single_environments(env_id, threads):
    n, config = 5, {"max_steps": 12} if env_id == "env.waypoints" else {"duration": 8}
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, size=(40, n, 2))
    with hilorl.VectorEnv(env_id, n, threads, **config) as vec:
        assert vec.num_envs == n and vec.num_threads == threads
        got = vector_rollout(vec, 100, actions)
    want = singles_rollout(env_id, n, 100, actions, **config)
    same(got, want)
    # episodes did end and restart inside the window
    assert sum(int(te.sum() + tr.sum()) for _, _, te, tr in got[1:]) >= n


def test_autoreset_next_step_semantics_and_episode_info():
    with hilorl.VectorEnv("env.waypoints", 3, 2, max_steps=4) as vec:
        obs, info = vec.reset(seed=[7, 8, 9])
        assert obs.shape == (3, 9) and obs.dtype == np.float64
        assert list(info["seed"]) == [7, 8, 9]
        assert vec.observation_space.shape == (3, 9) and vec.single_action_space.shape == (2,)
        for _ in range(3):
            _, _, te, tr, info = vec.step(np.zeros((3, 2)))
            assert info == {}
        o, r, te, tr, info = vec.step(np.zeros((3, 2)))
        assert tr.all() and not te.any()
        assert info["_steps"].all() and list(info["steps"]) == [4.0, 4.0, 4.0]
        assert set(info) == {m for name in vec.metric_names for m in (name, "_" + name)}
        # the next step resets instead of stepping: reward 0, not ended, the episode's first obs
        o, r, te, tr, info = vec.step(np.ones((3, 2)))
        assert not te.any() and not tr.any() and np.array_equal(r, np.zeros(3)) and info == {}
        single = hilorl.make("env.waypoints", max_steps=4)
        single.reset(seed=7)
        assert np.array_equal(o[0], single.reset()[0])
        for _ in range(4):  # the new episodes run to their own limit again
            _, _, te, tr, _ = vec.step(np.zeros((3, 2)))
        assert tr.all()


def test_one_thread_and_two_give_the_same_numbers():
    actions = np.random.default_rng(3).uniform(-1, 1, size=(30, 4, 2))
    runs = []
    for threads in (1, 2):
        with hilorl.VectorEnv("env.highway", 4, threads) as vec:
            runs.append(vector_rollout(vec, 5, actions))
    same(runs[0], runs[1])


def test_bad_input_to_the_pool():
    with pytest.raises(hilorl.InvalidArgumentError, match="num_envs must be at least 1"):
        hilorl.VectorEnv("env.waypoints", 0)
    with pytest.raises(hilorl.InvalidArgumentError, match="no env component with id 'env.nope'"):
        hilorl.VectorEnv("env.nope", 2)
    with pytest.raises(hilorl.InvalidArgumentError, match="unknown config key"):
        hilorl.VectorEnv("env.waypoints", 2, radus=1)
    vec = hilorl.VectorEnv("env.waypoints", 2, 2)
    vec.reset(seed=0)
    with pytest.raises(hilorl.InvalidArgumentError, match=r"the actions have shape \(2,3\), expected \(2, 2\)"):
        vec.step(np.zeros((2, 3)))
    with pytest.raises(hilorl.NumericError, match=r"VectorEnv.step: action\[1\]\[0 \(vx\)\] is NaN"):
        vec.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    # nothing moved on the refused step: the next one is every environment's first
    ref = hilorl.VectorEnv("env.waypoints", 2, 2)
    ref.reset(seed=0)
    assert np.array_equal(vec.step(np.zeros((2, 2)))[0], ref.step(np.zeros((2, 2)))[0])
    with pytest.raises(hilorl.InvalidArgumentError, match="3 seeds for 2 environments"):
        vec.reset(seed=[1, 2, 3])
    vec.close()
    with pytest.raises(hilorl.StateError, match="closed"):
        vec.step(np.zeros((2, 2)))

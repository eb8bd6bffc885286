"""A plain training loop over the vectorised highway environment: the cross-entropy method on a
linear policy (action = tanh(W [obs, 1])), each candidate scored on its own environment of the pool.
Usage: python3 highway_vector.py [ITERATIONS]"""
import sys

import numpy as np

import hilorl

iterations = int(sys.argv[1]) if len(sys.argv) > 1 else 30
n, horizon = 16, 100
vec = hilorl.VectorEnv("env.highway", num_envs=n, num_threads=2)
obs_dim, act_dim = vec.single_observation_space.shape[0], vec.single_action_space.shape[0]
rng = np.random.default_rng(0)
mean, std = np.zeros((act_dim, obs_dim + 1)), np.full((act_dim, obs_dim + 1), 0.3)
for it in range(iterations):
    params = mean + std * rng.standard_normal((n, act_dim, obs_dim + 1))  # one candidate per environment
    obs, _ = vec.reset(seed=1000 * it)
    returns, alive, crashed = np.zeros(n), np.ones(n, dtype=bool), np.zeros(n)
    for t in range(horizon):
        x = np.concatenate([np.tanh(obs / 20.0), np.ones((n, 1))], axis=1)
        obs, reward, terminated, truncated, info = vec.step(np.tanh(np.einsum("nij,nj->ni", params, x)))
        returns += reward * alive
        if "crashed" in info:  # the metrics of the episodes that ended at this step
            crashed = np.where(info["_crashed"] & alive, info["crashed"], crashed)
        alive &= ~(terminated | truncated)  # each candidate is scored on its first episode
        if not alive.any():
            break
    elite = params[np.argsort(returns)[-4:]]
    mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.02
    print(f"iteration {it}: mean return {returns.mean():.2f}, best {returns.max():.2f}, crashed {crashed.mean():.2f}")
vec.close()

"""Step an environment through the embedding API (Gymnasium-style wrapper in hilorl.py).

Usage: python3 host.py [PATH/TO/libhilorl.so] [ENV_ID]
"""
import sys

from hilorl import Runtime

rt = Runtime(sys.argv[1] if len(sys.argv) > 1 else "libhilorl.so")
env = rt.make_env(sys.argv[2] if len(sys.argv) > 2 else "env.waypoints")
print("hilorl", rt.version, rt.component_count(), "components")
obs, info = env.reset(seed=7)
steps, total, done = 0, 0.0, False
while not done:
    obs, reward, terminated, truncated, info = env.step([1.0] + [0.0] * (env.action_dim - 1))
    total += reward
    steps += 1
    done = terminated or truncated
print(f"episode: {steps} steps, return {total:.4f}, obs[0] {obs[0]:.4f}")
env.close()
rt.close()

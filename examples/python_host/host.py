"""A Python program that embeds hilorl through ctypes: load the plugins, step an environment.

Usage: python3 host.py [PATH/TO/libhilorl.so] [ENV_ID]
"""
import ctypes
import sys

lib_path = sys.argv[1] if len(sys.argv) > 1 else "libhilorl.so"
env_id = sys.argv[2] if len(sys.argv) > 2 else "env.waypoints"
lib = ctypes.CDLL(lib_path)

c_double_p = ctypes.POINTER(ctypes.c_double)
u32_p = ctypes.POINTER(ctypes.c_uint32)
lib.hilorl_version.restype = ctypes.c_char_p
lib.hilorl_runtime_create.restype = ctypes.c_void_p
lib.hilorl_runtime_destroy.argtypes = [ctypes.c_void_p]
lib.hilorl_runtime_last_error.argtypes = [ctypes.c_void_p]
lib.hilorl_runtime_last_error.restype = ctypes.c_char_p
lib.hilorl_runtime_load_search_path.argtypes = [ctypes.c_void_p]
lib.hilorl_runtime_component_count.argtypes = [ctypes.c_void_p]
lib.hilorl_runtime_component_count.restype = ctypes.c_uint32
lib.hilorl_env_create.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p]
lib.hilorl_env_create.restype = ctypes.c_void_p
lib.hilorl_env_destroy.argtypes = [ctypes.c_void_p]
lib.hilorl_env_last_error.argtypes = [ctypes.c_void_p]
lib.hilorl_env_last_error.restype = ctypes.c_char_p
lib.hilorl_env_observation_dim.argtypes = [ctypes.c_void_p]
lib.hilorl_env_observation_dim.restype = ctypes.c_uint32
lib.hilorl_env_action_dim.argtypes = [ctypes.c_void_p]
lib.hilorl_env_action_dim.restype = ctypes.c_uint32
lib.hilorl_env_reset.argtypes = [ctypes.c_void_p, ctypes.c_uint64, c_double_p]
lib.hilorl_env_step.argtypes = [ctypes.c_void_p, c_double_p, c_double_p, c_double_p, u32_p, u32_p]


def check(status, message):
    if status != 0:
        raise RuntimeError(message().decode())


rt = lib.hilorl_runtime_create()
check(lib.hilorl_runtime_load_search_path(rt), lambda: lib.hilorl_runtime_last_error(rt))
print("hilorl", lib.hilorl_version().decode(), lib.hilorl_runtime_component_count(rt), "components")
env = lib.hilorl_env_create(rt, env_id.encode(), b"{}")
if not env:
    raise RuntimeError(lib.hilorl_runtime_last_error(rt).decode())
obs = (ctypes.c_double * lib.hilorl_env_observation_dim(env))()
act = (ctypes.c_double * lib.hilorl_env_action_dim(env))()
check(lib.hilorl_env_reset(env, 7, obs), lambda: lib.hilorl_env_last_error(env))
act[0] = 1.0
reward, term, trunc = ctypes.c_double(), ctypes.c_uint32(), ctypes.c_uint32()
steps, total = 0, 0.0
while not (term.value or trunc.value):
    check(lib.hilorl_env_step(env, act, obs, ctypes.byref(reward), ctypes.byref(term), ctypes.byref(trunc)),
          lambda: lib.hilorl_env_last_error(env))
    total += reward.value
    steps += 1
print(f"episode: {steps} steps, return {total:.4f}, obs[0] {obs[0]:.4f}")
lib.hilorl_env_destroy(env)
lib.hilorl_runtime_destroy(rt)

"""A small Pythonic wrapper over libhilorl.so (ctypes, standard library only).

    rt = Runtime("path/to/libhilorl.so")          # loads the plugin search path
    env = rt.make_env("env.waypoints")            # Gymnasium-style API
    obs, info = env.reset(seed=7)
    obs, reward, terminated, truncated, info = env.step([1.0, 0.0])
    t = rt.trainer("env.waypoints", "runs/wp", config={"planner_training": {"epochs": 5}})
    t.run(progress=lambda stage, epoch, epochs, steps, success: ...)   # -> evaluation dict
    t.synthesise(traces=500)                                           # -> automaton summary
"""
import ctypes
import json

_dp = ctypes.POINTER(ctypes.c_double)
_u32p = ctypes.POINTER(ctypes.c_uint32)
_PROGRESS = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_uint32, ctypes.c_uint32,
                             ctypes.c_uint64, ctypes.c_double)
NO_JOINT, FLAT, RESUME = 1, 2, 4


class HilorlError(RuntimeError):
    pass


def _bind(lib):
    sig = {
        "hilorl_version": ([], ctypes.c_char_p),
        "hilorl_runtime_create": ([], ctypes.c_void_p),
        "hilorl_runtime_destroy": ([ctypes.c_void_p], None),
        "hilorl_runtime_last_error": ([ctypes.c_void_p], ctypes.c_char_p),
        "hilorl_runtime_load_search_path": ([ctypes.c_void_p], ctypes.c_int32),
        "hilorl_runtime_load_plugin": ([ctypes.c_void_p, ctypes.c_char_p], ctypes.c_int32),
        "hilorl_runtime_component_count": ([ctypes.c_void_p], ctypes.c_uint32),
        "hilorl_env_create": ([ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p], ctypes.c_void_p),
        "hilorl_env_destroy": ([ctypes.c_void_p], None),
        "hilorl_env_last_error": ([ctypes.c_void_p], ctypes.c_char_p),
        "hilorl_env_observation_dim": ([ctypes.c_void_p], ctypes.c_uint32),
        "hilorl_env_action_dim": ([ctypes.c_void_p], ctypes.c_uint32),
        "hilorl_env_reset": ([ctypes.c_void_p, ctypes.c_uint64, _dp], ctypes.c_int32),
        "hilorl_env_step": ([ctypes.c_void_p, _dp, _dp, _dp, _u32p, _u32p], ctypes.c_int32),
        "hilorl_trainer_create": ([ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_uint32],
                                  ctypes.c_void_p),
        "hilorl_trainer_open": ([ctypes.c_void_p, ctypes.c_char_p], ctypes.c_void_p),
        "hilorl_trainer_destroy": ([ctypes.c_void_p], None),
        "hilorl_trainer_last_error": ([ctypes.c_void_p], ctypes.c_char_p),
        "hilorl_trainer_set_progress": ([ctypes.c_void_p, _PROGRESS, ctypes.c_void_p], ctypes.c_int32),
        "hilorl_trainer_run": ([ctypes.c_void_p], ctypes.c_int32),
        "hilorl_trainer_evaluate": ([ctypes.c_void_p, ctypes.c_uint32], ctypes.c_int32),
        "hilorl_trainer_synthesise": ([ctypes.c_void_p, ctypes.c_uint32, ctypes.c_uint32, ctypes.c_char_p],
                                      ctypes.c_int32),
        "hilorl_trainer_result_json": ([ctypes.c_void_p], ctypes.c_char_p),
    }
    for name, (args, res) in sig.items():
        f = getattr(lib, name)
        f.argtypes, f.restype = args, res


class Runtime:
    def __init__(self, lib_path="libhilorl.so", search_path=True):
        self.lib = ctypes.CDLL(lib_path)
        _bind(self.lib)
        self._rt = self.lib.hilorl_runtime_create()
        if not self._rt:
            raise MemoryError("hilorl_runtime_create")
        if search_path:
            self._check(self.lib.hilorl_runtime_load_search_path(self._rt))

    def _check(self, status):
        if status != 0:
            raise HilorlError(self.lib.hilorl_runtime_last_error(self._rt).decode())

    @property
    def version(self):
        return self.lib.hilorl_version().decode()

    def load_plugin(self, path):
        self._check(self.lib.hilorl_runtime_load_plugin(self._rt, path.encode()))

    def component_count(self):
        return self.lib.hilorl_runtime_component_count(self._rt)

    def make_env(self, env_id, config=None):
        return Env(self, env_id, config)

    def trainer(self, env_id, out_dir, config=None, flags=0):
        return Trainer(self, env_id, out_dir, config, flags)

    def open_run(self, run_dir):
        return Trainer(self, None, run_dir, None, 0, open_existing=True)

    def close(self):
        if self._rt:
            self.lib.hilorl_runtime_destroy(self._rt)
            self._rt = None


class Env:
    """Gymnasium-style: reset(seed) -> (obs, info); step(a) -> (obs, reward, terminated, truncated, info)."""

    def __init__(self, rt, env_id, config=None):
        self._rt, lib = rt, rt.lib
        self._env = lib.hilorl_env_create(rt._rt, env_id.encode(), json.dumps(config or {}).encode())
        if not self._env:
            raise HilorlError(lib.hilorl_runtime_last_error(rt._rt).decode())
        self.observation_dim = lib.hilorl_env_observation_dim(self._env)
        self.action_dim = lib.hilorl_env_action_dim(self._env)
        self._obs = (ctypes.c_double * self.observation_dim)()
        self._act = (ctypes.c_double * self.action_dim)()

    def _check(self, status):
        if status != 0:
            raise HilorlError(self._rt.lib.hilorl_env_last_error(self._env).decode())

    def reset(self, seed=0):
        self._check(self._rt.lib.hilorl_env_reset(self._env, seed, self._obs))
        return list(self._obs), {}

    def step(self, action):
        for i, a in enumerate(action):
            self._act[i] = float(a)
        r, term, trunc = ctypes.c_double(), ctypes.c_uint32(), ctypes.c_uint32()
        self._check(self._rt.lib.hilorl_env_step(self._env, self._act, self._obs, ctypes.byref(r), ctypes.byref(term),
                                                 ctypes.byref(trunc)))
        return list(self._obs), r.value, bool(term.value), bool(trunc.value), {}

    def close(self):
        if self._env:
            self._rt.lib.hilorl_env_destroy(self._env)
            self._env = None


class Trainer:
    def __init__(self, rt, env_id, out_dir, config, flags, open_existing=False):
        self._rt, lib = rt, rt.lib
        if open_existing:
            self._t = lib.hilorl_trainer_open(rt._rt, out_dir.encode())
        else:
            self._t = lib.hilorl_trainer_create(rt._rt, env_id.encode() if env_id else None,
                                                json.dumps(config or {}).encode(), out_dir.encode(), flags)
        if not self._t:
            raise HilorlError(lib.hilorl_runtime_last_error(rt._rt).decode())
        self._callback = None

    def _result(self, status):
        if status != 0:
            raise HilorlError(self._rt.lib.hilorl_trainer_last_error(self._t).decode())
        return json.loads(self._rt.lib.hilorl_trainer_result_json(self._t).decode())

    def run(self, progress=None):
        if progress:
            self._callback = _PROGRESS(lambda _u, stage, e, n, steps, s: progress(stage.decode(), e, n, steps, s))
            self._rt.lib.hilorl_trainer_set_progress(self._t, self._callback, None)
        return self._result(self._rt.lib.hilorl_trainer_run(self._t))

    def evaluate(self, episodes=100):
        return self._result(self._rt.lib.hilorl_trainer_evaluate(self._t, episodes))

    def synthesise(self, traces=1000, replay_episodes=100, out_dir=None):
        return self._result(self._rt.lib.hilorl_trainer_synthesise(self._t, traces, replay_episodes,
                                                                   out_dir.encode() if out_dir else None))

    def close(self):
        if self._t:
            self._rt.lib.hilorl_trainer_destroy(self._t)
            self._t = None

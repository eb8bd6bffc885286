"""hilorl: hierarchical logical reinforcement learning, from Python.

    import hilorl
    env = hilorl.make("env.highway")                  # Gymnasium's API
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    run = hilorl.train({"planner_training": {"epochs": 5}}, env="env.waypoints", out="runs/wp")
    print(run.result["metrics"], run.automaton()["states"])

The environments, predicate generators, policies and planners are the runtime's plugins, found on
its plugin search path (HILORL_PLUGIN_PATH, then the folder shipped with the package);
hilorl.plugins() lists them. With gymnasium installed, the environments are also registered as
gymnasium ids: hilorl/Highway-v0, hilorl/Waypoints-v0, ...
"""
from ._hilorl import (CorruptError, Error, InternalError, InvalidArgumentError, NumericError, StateError,
                      UnsupportedError, component, load_plugin, plugins, set_output_checks, skipped)
from ._hilorl import version as _version
from .envs import Env, VectorEnv, make
from .spaces import Box
from .training import Run, check_component, register_predicates, train

__version__ = _version()
__all__ = ["Env", "VectorEnv", "make", "Box", "Run", "train", "register_predicates", "check_component", "plugins", "component",
           "load_plugin", "skipped", "set_output_checks", "gym_id", "Error", "InvalidArgumentError",
           "StateError", "NumericError", "UnsupportedError", "CorruptError", "InternalError"]


def gym_id(env_id):
    """The gymnasium id of an environment: "env.highway" -> "hilorl/Highway-v0"."""
    name = env_id[4:] if env_id.startswith("env.") else env_id
    return "hilorl/" + "".join(p[:1].upper() + p[1:] for p in name.replace("-", "_").replace(".", "_").split("_")) + "-v0"


def _register_gymnasium():
    try:
        import gymnasium
    except ImportError:
        return
    for c in plugins():
        if c["kind"] == "env" and gym_id(c["id"]) not in gymnasium.registry:
            # The environments truncate their own episodes: no TimeLimit wrapper.
            gymnasium.register(gym_id(c["id"]), entry_point=make, kwargs={"env_id": c["id"]}, disable_env_checker=False)


_register_gymnasium()

"""Environments with Gymnasium's API, and the vectorised pool."""
import json
import shutil
import subprocess

import numpy as np

from . import _hilorl, spaces

try:  # pragma: no cover - depends on the environment
    import gymnasium as _gym
    _EnvBase = _gym.Env
except ImportError:  # pragma: no cover
    _gym = None
    _EnvBase = object


def _rasteriser():
    """A function SVG text -> (h, w, 3) uint8 array, or None: cairosvg or rsvg-convert to draw, Pillow
    to decode (Debian: python3-cairosvg or librsvg2-bin, and python3-pil)."""
    try:
        import io
        from PIL import Image
    except ImportError:
        return None
    try:
        import cairosvg
        draw = lambda svg: cairosvg.svg2png(bytestring=svg.encode())
    except ImportError:
        exe = shutil.which("rsvg-convert")
        if not exe:
            return None
        draw = lambda svg: subprocess.run([exe, "--format=png"], input=svg.encode(), capture_output=True,
                                          check=True).stdout
    return lambda svg: np.asarray(Image.open(io.BytesIO(draw(svg))).convert("RGB"))


def _config_json(config):
    try:
        return json.dumps(config)
    except TypeError as e:
        raise _hilorl.InvalidArgumentError(f"the config is not JSON-serialisable: {e}") from None


class Env(_EnvBase):
    """One environment, Gymnasium's API exactly:

    reset(seed=None, options=None) -> (obs, info); step(action) -> (obs, reward, terminated,
    truncated, info); observation_space / action_space (float64 Box with bounds and `names`);
    render() (render_mode "svg": the SVG text; "rgb_array": an (h, w, 3) uint8 array, where a
    rasteriser is available; None without a render_mode); close().

    reset(seed=s) starts episode s (the same as `hilorl rollout --seed s`); reset() continues the
    stream of episodes the last seeded reset began (before any, from the system's entropy), so a
    seed reproduces every later episode too. info of reset has "seed" (the episode's seed); the
    last step's info has the episode's metrics (env.metrics() gives them at any time).
    """

    def __init__(self, env_id, render_mode=None, **config):
        self._core = _hilorl.Env(env_id, _config_json(config))
        self.id = env_id
        self.config = json.loads(self._core.config_json)
        obs, act = self._core.space(0), self._core.space(1)
        self.observation_space = spaces.box(obs["low"], obs["high"], obs["names"])
        self.action_space = spaces.box(act["low"], act["high"], act["names"])
        self.observation_docs, self.action_docs = obs["docs"], act["docs"]
        modes = (["svg"] + (["rgb_array"] if _rasteriser() else [])) if self._core.can_render else []
        self.metadata = {"render_modes": modes, "render_fps": 15}
        if render_mode is not None and render_mode not in modes:
            raise _hilorl.UnsupportedError(
                f"{env_id}: render_mode {render_mode!r} is not available (available: {modes}; 'svg' needs an "
                "environment that renders, 'rgb_array' also "
                "Pillow and cairosvg or rsvg-convert)")
        self.render_mode = render_mode
        self.max_episode_steps = self._core.max_episode_steps
        self.metric_names = list(self._core.metric_names)
        self._predicates = None

    def reset(self, *, seed=None, options=None):
        if options:
            raise _hilorl.InvalidArgumentError(f"{self.id}: reset: no options are supported, got {options!r}")
        out = self._core.reset(seed)  # checks the seed first
        if _gym is not None:
            super().reset(seed=seed)  # seeds self.np_random as gymnasium expects
        return out

    def step(self, action):
        return self._core.step(action)

    def metrics(self):
        """The current episode's metrics so far, by name."""
        return self._core.metrics()

    @property
    def success_metric(self):
        return self._core.success_metric

    @property
    def skills(self):
        """The environment's skills (its options' tasks): a list of (name, description)."""
        return self._core.skills()

    def predicates(self, obs):
        """The environment's default predicates (the task's predicate generators) over `obs`: a list
        of (value, id, text), value in [0, 1]."""
        if self._predicates is None:
            self._predicates = [_hilorl.Predicates(comp, cfg, self._core) for comp, cfg in self._core.predicate_hints()]
        out = []
        for gen in self._predicates:
            values = gen.evaluate(np.asarray(obs, dtype=np.float64))
            out += [(float(values[i]),) + gen.describe(i) for i in range(gen.count())]
        return out

    def render(self):
        """The frame in render_mode (None without one, as in gymnasium); render_svg() at any time."""
        if self.render_mode == "rgb_array":
            return _rasteriser()(self._core.render_svg())
        if self.render_mode == "svg":
            return self._core.render_svg()
        return None

    def render_svg(self):
        """The current frame as an SVG document (UnsupportedError when the environment cannot render)."""
        return self._core.render_svg()

    def save(self):
        """The full state as bytes (episode, seeds and the simulation)."""
        return self._core.save()

    def restore(self, state):
        self._core.restore(state)

    def close(self):
        self._core.close()

    def __repr__(self):
        return f"hilorl.Env({self.id!r})"


def make(env_id, render_mode=None, **config):
    """hilorl.make("env.highway", vehicles_count=30) -> Env; the config keys are the component's
    (hilorl.component(id)["default_config"]); an unknown one is an InvalidArgumentError."""
    return Env(env_id, render_mode=render_mode, **config)


class VectorEnv:
    """num_envs environments stepped together by num_threads C++ threads, with numpy batches.

    reset(seed=None) -> (obs (n, dim), info); seed s gives environment i the seed s + i (a list
    gives each its own). step(actions (n, act_dim)) -> (obs, rewards, terminated, truncated,
    info), all arrays of n. Gymnasium 1.x's autoreset ("next step"): after an environment's episode
    ends, its next step() ignores its action and resets it (continuing its seed stream, as
    Env.reset() does), returning the first observation with reward 0 and terminated = truncated =
    False. info has, for the environments whose episode ended at this step, each metric as an
    array of n and a mask "_<metric>" saying which entries are set.
    """

    def __init__(self, env_id, num_envs, num_threads=1, **config):
        self._core = _hilorl.VectorEnv(env_id, _config_json(config), int(num_envs), int(num_threads))
        self.id = env_id
        self.num_envs = self._core.num_envs
        self.num_threads = self._core.num_threads
        obs, act = self._core.space(0), self._core.space(1)
        self.single_observation_space = spaces.box(obs["low"], obs["high"], obs["names"])
        self.single_action_space = spaces.box(act["low"], act["high"], act["names"])
        self.observation_space = spaces.batch(self.single_observation_space, self.num_envs)
        self.action_space = spaces.batch(self.single_action_space, self.num_envs)
        self.metric_names = list(self._core.metric_names)
        self.metadata = {"autoreset_mode": "NextStep"}

    def reset(self, *, seed=None, options=None):
        if options:
            raise _hilorl.InvalidArgumentError(f"{self.id}: VectorEnv.reset: no options are supported, got {options!r}")
        return self._core.reset(seed)

    def step(self, actions):
        return self._core.step(actions)

    def close(self):
        self._core.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

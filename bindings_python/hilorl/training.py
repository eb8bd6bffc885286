"""Training, evaluation and synthesis, and predicate generators written in Python."""
import json
import os

from . import _hilorl


class Run:
    """A run directory: Run(dir) opens a finished (or checkpointed) run; hilorl.train returns one.

    result: the final evaluation (eval.json) as a dict; config: the resolved config;
    evaluate(episodes) -> dict; automaton() -> the synthesised automaton (automaton.json) as a
    dict, synthesising it first when the run has none; synthesise(traces, replay_episodes) -> the
    synthesis summary; report(frames=6) -> the path of report.html.
    """

    def __init__(self, dir, _trainer=None, _result=None):
        if _trainer is None and not os.path.isfile(os.path.join(dir, "config.json")):
            raise _hilorl.InvalidArgumentError(f"Run: {os.fspath(dir)} is not a run directory (it has no config.json)")
        self._t = _trainer if _trainer is not None else _hilorl.Trainer.open(os.fspath(dir))
        self.dir = self._t.out_dir
        self.config = json.loads(self._t.config_json)
        self.result = _result
        if self.result is None and os.path.isfile(os.path.join(self.dir, "eval.json")):
            with open(os.path.join(self.dir, "eval.json")) as f:
                self.result = json.load(f)

    def evaluate(self, episodes=None):
        """The evaluation over `episodes` seeded episodes (default: the config's eval.episodes)."""
        n = self.config["eval"]["episodes"] if episodes is None else episodes
        return self._t.evaluate(_count(n, "episodes"))

    def synthesise(self, traces=None, replay_episodes=None, out=None):
        """Synthesise the automaton (defaults: the config's automaton.traces / replay_episodes),
        replay it against the planner and write it to out (default <run>/automaton)."""
        a = self.config["automaton"]
        return self._t.synthesise(_count(a["traces"] if traces is None else traces, "traces"),
                                  _count(a["replay_episodes"] if replay_episodes is None else replay_episodes,
                                         "replay_episodes"), os.fspath(out) if out else "")

    def automaton(self):
        path = os.path.join(self.dir, "automaton", "automaton.json")
        if not os.path.isfile(path):
            self.synthesise()
        with open(path) as f:
            return json.load(f)

    def report(self, frames=6):
        return self._t.report(_count(frames, "frames", least=0))

    def __repr__(self):
        return f"hilorl.Run({self.dir!r})"


def _count(n, what, least=1):
    if isinstance(n, bool) or not isinstance(n, int) or n < least or n >= 2 ** 32:
        raise _hilorl.InvalidArgumentError(f"{what} must be an integer of at least {least}, got {n!r}")
    return n


def train(config=None, out=None, env=None, seed=None, progress=None, no_joint=False, flat=False, resume=False):
    """Train a run as `hilorl train` does and return its Run (run.result: the evaluation).

    config: a dict of run-config keys (docs/config.md) or the path of a JSON file; env: the
    environment id, selecting its embedded preset (`--env`); seed: `--seed`; out: the run
    directory (default runs/<env>-s<seed>); progress(stage, epoch, epochs, env_steps, success):
    called after every epoch (raising in it, or Ctrl-C, which Python sees there, stops the run at the
    next episode with the last checkpoint kept, and the exception propagates); no_joint / flat / resume: `--no-joint`, `--flat`, `--resume`.
    """
    if isinstance(config, (str, os.PathLike)):
        with open(config) as f:
            text = f.read()
    else:
        cfg = dict(config or {})
        if seed is not None:
            cfg["seed"] = seed
        text = json.dumps(cfg)
        seed = None
    if seed is not None:  # a file and a seed: the seed overrides the file's, as --seed does
        cfg = json.loads(text)
        cfg["seed"] = seed
        text = json.dumps(cfg)
    if out is None:
        c = json.loads(text)
        eid = env or c.get("env", {}).get("id", "run")
        out = f"runs/{eid}-s{c.get('seed', 0)}"
    flags = (_hilorl.NO_JOINT if no_joint else 0) | (_hilorl.FLAT if flat else 0) | (_hilorl.RESUME if resume else 0)
    t = _hilorl.Trainer.create(env, text, os.fspath(out), flags, progress)
    result = t.run()
    return Run(None, _trainer=t, _result=result)


def register_predicates(id, cls, description="", default_config=None, config_docs=None):
    """Register a predicate generator written in Python under the component id `id`.

    cls(**config) makes an instance (config: default_config with the run's keys over it); the
    instance has count() -> int, describe(i) -> text or (id, text) or (id, text, sources), and
    evaluate(obs_batch) -> array (batch, count) of values in [0, 1]; optionally bind(space), called
    first with the observation space (a Box with `names`). Training then uses it by id exactly
    like a compiled plugin: {"predicates+": [{"id": id}]} in the run config.
    """
    _hilorl.register_predicates(id, cls, description, default_config or {}, config_docs)


def check_component(id, seed=0, config=None, env=None, env_config=None):
    """The conformance kit's checks of a predicate generator, policy or planner, run in this process
    (hilorl-conformance checks plugin files): {"ok": bool, "results": [{"check", "status",
    "reason"}]}. env: the environment whose observation space it is bound to (default: a synthetic
    box, then the shipped environments); seed: the randomised checks' seed."""
    options = {"seed": seed}
    if config is not None:
        options["config"] = config
    if env is not None:
        options["env"] = env
    if env_config is not None:
        options["env_config"] = env_config
    return _hilorl.check_component(id, json.dumps(options))

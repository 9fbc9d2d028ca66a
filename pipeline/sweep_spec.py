"""Sweep files: a grid of configurations x env ids x seeds, each cell one ordinary training run (a trial).

A sweep YAML (``configs/sweeps/NAME.yaml``)::

    name: headline                      # default: the file's stem
    seeds: [0, 1, 2, 3, 4]              # or a count: 5 means 0..4
    envs: [AmphibianHuntEasy-v1, AmphibianHunt-v1, AmphibianHuntHard-v1]
    seeds_per_env: {AmphibianHuntHard-v1: 10}   # optional: these envs' seeds instead (a count or a list)
    configurations:                     # name -> train.py settings
      ppo: {algo: ppo, timesteps: 3000000}
      sac: {algo: sac, config: configs/sac.yaml, timesteps: 1000000, n_envs: 8, params: {learning_starts: 10000}}
      ppo-pixels: {algo: ppo, env_kwargs: {obs_mode: pixels}}   # the env's keywords (train.py --env-kwargs)
    trial: {checkpoint_every: 50000, eval_every: 50000, eval_episodes: 32}   # per-run train.py options
    resources: {cpus_per_trial: 1}      # Ray resources a trial reserves
    max_failures: 2                     # retries of a failed trial (its worker died, it raised)
    max_concurrent_trials: null         # null: as many as the resources allow
    evaluation: {episodes: 100, seed: 10000}   # what evaluate.py --sweep uses by default

Trials are named ``<configuration>-<env id>-s<seed>`` and run in ``<sweep dir>/trials/<name>/``.
They start seed by seed (all cells' seed 0, then seed 1, ...), so a grid stopped early stays even.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.errors import ConfigError
from agents.policy import ALGO_NAMES
from envs.hunt.scenarios import TIER_OF

from .hyperparams import read_yaml
from .training import DEFAULT_CONFIG, run_config

ROOT = Path(__file__).resolve().parents[1]
TOP_KEYS = {"name", "description", "seeds", "seeds_per_env", "envs", "configurations", "trial", "resources",
            "max_failures", "max_concurrent_trials", "evaluation"}
CONFIG_KEYS = {"algo", "config", "timesteps", "n_envs", "params", "env_kwargs"}
TRIAL_KEYS = {"checkpoint_every", "eval_every", "eval_episodes"}
EVALUATION = {"episodes": 100, "seed": 10000}  # evaluate.py --sweep's defaults


@dataclass(frozen=True)
class Trial:
    name: str
    configuration: str
    algo: str
    env: str
    seed: int
    cfg: dict[str, Any]  # the run's resolved config.yaml


@dataclass
class Sweep:
    name: str
    trials: list[Trial]
    cpus_per_trial: float = 1.0
    max_failures: int = 2
    max_concurrent_trials: int | None = None
    evaluation: dict[str, int] = field(default_factory=lambda: dict(EVALUATION))
    source: dict[str, Any] = field(default_factory=dict)  # the YAML as read, saved as sweep.yaml

    def trial_dir(self, sweep_dir: Path, trial: Trial) -> Path:
        return Path(sweep_dir) / "trials" / trial.name


def trial_name(configuration: str, env_id: str, seed: int) -> str:
    """A trial's name, and its dir's: ``<configuration>-<env id>-s<seed>``."""
    return f"{configuration}-{env_id}-s{seed}"


def _positive_int(value: Any, name: str, allow_zero: bool = False) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < (0 if allow_zero else 1):
        raise ConfigError(f"{name} must be {'a non-negative' if allow_zero else 'a positive'} integer, got {value!r}")
    return value


def _mapping(value: Any, name: str, allowed: set[str]) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(f"{name} must be a mapping, got {value!r}")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ConfigError(f"unknown key {name}.{unknown[0]}; allowed: {sorted(allowed)}")
    return value


def _check_name(value: Any, what: str) -> str:
    """Names become directory names: letters, digits, '-' and '_' only."""
    text = str(value)
    if not text or not text.replace("-", "").replace("_", "").isalnum():
        raise ConfigError(f"{what} must be letters, digits, '-' or '_', got {value!r}")
    return text


def _config_path(value: Any, algo: str, where: Path) -> str:
    """Config files resolve against the project root (then the sweep file's folder): workers may run elsewhere."""
    rel = Path(value) if value is not None else Path(DEFAULT_CONFIG[algo])
    if rel.is_absolute():
        return str(rel)
    for base in (ROOT, where):
        if (base / rel).is_file():
            return str((base / rel).resolve())
    raise ConfigError(f"config file not found: {rel}")


def _seed_list(value: Any, name: str) -> list[int]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = list(range(_positive_int(value, name)))
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{name} must be a count or a non-empty list of integers, got {value!r}")
    value = [_positive_int(s, f"{name}[]", allow_zero=True) for s in value]
    if len(set(value)) != len(value):
        raise ConfigError(f"{name} must not repeat, got {value}")
    return value


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file; ConfigError names the bad key (before any trial starts)."""
    path = Path(path)
    data = _mapping(read_yaml(path, "sweep file"), "sweep", TOP_KEYS)
    name = _check_name(data.get("name") or path.stem, "name")
    seeds = _seed_list(data.get("seeds", 5), "seeds")
    env_ids = data.get("envs")
    if not isinstance(env_ids, list) or not env_ids:
        raise ConfigError(f"envs must be a non-empty list of env ids, got {env_ids!r}")
    for env_id in env_ids:
        if env_id not in TIER_OF:
            raise ConfigError(f"unknown env id in envs: {env_id!r}; choose from {sorted(TIER_OF)}")
    per_env = _mapping(data.get("seeds_per_env"), "seeds_per_env", set(env_ids))
    env_seeds = {e: _seed_list(per_env[e], f"seeds_per_env.{e}") if e in per_env else seeds for e in env_ids}
    order = list(dict.fromkeys(s for e in env_ids for s in env_seeds[e]))  # seed-major order, below
    configs = data.get("configurations")
    if not isinstance(configs, dict) or not configs:
        raise ConfigError("configurations must be a non-empty mapping of name -> settings")
    trial_opts = _mapping(data.get("trial"), "trial", TRIAL_KEYS)
    resources = _mapping(data.get("resources"), "resources", {"cpus_per_trial"})
    cpus = resources.get("cpus_per_trial", 1)
    if isinstance(cpus, bool) or not isinstance(cpus, (int, float)) or not cpus > 0:
        raise ConfigError(f"resources.cpus_per_trial must be a positive number, got {cpus!r}")
    max_failures = _positive_int(data.get("max_failures", 2), "max_failures", allow_zero=True)
    concurrent = data.get("max_concurrent_trials")
    if concurrent is not None:
        concurrent = _positive_int(concurrent, "max_concurrent_trials")
    evaluation = {**EVALUATION, **_mapping(data.get("evaluation"), "evaluation", set(EVALUATION))}
    _positive_int(evaluation["episodes"], "evaluation.episodes")
    _positive_int(evaluation["seed"], "evaluation.seed", allow_zero=True)

    trials = []
    for cname, settings in configs.items():
        where = f"configurations.{cname}"
        cname = _check_name(cname, "configuration names")
        settings = _mapping(settings, where, CONFIG_KEYS)
        algo = settings.get("algo")
        if algo not in ALGO_NAMES:
            raise ConfigError(f"{where}.algo must be one of {sorted(ALGO_NAMES)}, got {algo!r}")
        params = settings.get("params") or {}
        if not isinstance(params, dict):
            raise ConfigError(f"{where}.params must be a mapping of hyperparameter -> value, got {params!r}")
        overrides = []
        for key, value in params.items():
            try:  # JSON is YAML: apply_overrides parses it back to the same value
                overrides.append(f"{key}={json.dumps(value)}")
            except TypeError as exc:
                raise ConfigError(f"{where}.params.{key}: plain numbers, strings, lists and mappings only, "
                                  f"got {value!r}") from exc
        timesteps = settings.get("timesteps")
        if timesteps is not None:
            _positive_int(timesteps, f"configurations.{cname}.timesteps")
        n_envs = settings.get("n_envs")
        if n_envs is not None:
            _positive_int(n_envs, f"configurations.{cname}.n_envs")
        try:
            config_file = _config_path(settings.get("config"), algo, path.parent)
        except ConfigError as exc:
            raise ConfigError(f"{where}.config: {exc}") from exc
        env_kwargs = settings.get("env_kwargs")
        if env_kwargs is not None and not isinstance(env_kwargs, dict):
            raise ConfigError(f"{where}.env_kwargs must be a mapping of env keyword -> value, got {env_kwargs!r}")
        for env_id in env_ids:
            for seed in env_seeds[env_id]:
                try:
                    cfg = run_config(algo, env_id, seed, timesteps, config_file, overrides, n_envs, **trial_opts,
                                     env_kwargs=env_kwargs)
                except ConfigError as exc:  # (the env keywords' checks name train.py's flag: name the key)
                    text = str(exc).replace("--env-kwargs: ", f"{where}.env_kwargs: ", 1)
                    raise ConfigError(text if text != str(exc) else f"{where}: {exc}") from exc
                cfg["sweep"] = {"name": name, "configuration": cname}
                trials.append(Trial(trial_name(cname, env_id, seed), str(cname), algo, env_id, seed, cfg))
    # Seed-major order (Tune starts trials in this order): a grid stopped early, or finished across sessions,
    # has every cell at the same seed count give or take one, instead of some tiers done and others empty.
    trials.sort(key=lambda t: order.index(t.seed))
    names = [t.name for t in trials]
    if len(set(names)) != len(names):  # configuration keys 1 and "1", say
        dup = next(n for n in names if names.count(n) > 1)
        raise ConfigError(f"configurations give two trials the same name {dup!r}; rename one")
    return Sweep(name, trials, float(cpus), max_failures, concurrent, evaluation, data)

"""PPO and SAC from Stable-Baselines3 on the native vector env: hyperparameters, env building, loading.

SB3 is wrapped, not subclassed: `ALGOS` maps names to SB3's classes. Hyperparameters live in YAML keyed by
env id (RL Zoo style), with plain values only; `activation_fn` is a name from `ACTIVATIONS`.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
from torch import nn

from envs.hunt import SCENARIOS
from envs.hunt.sb3_vec import HuntSB3VecEnv

ALGOS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}
ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}
TIER_OF = {spec["id"]: tier for tier, spec in SCENARIOS.items()}
RUN_KEYS = ("n_envs", "n_timesteps", "policy", "normalize")  # hyperparameters that are not SB3 arguments


class ConfigError(ValueError):
    """A bad hyperparameter file or override (the CLIs turn it into exit code 2)."""


def read_yaml(path: str | Path, what: str = "config file") -> Any:
    """A YAML file's content; ConfigError (naming ``what`` and the path) when missing or malformed."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} not found: {path}")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"malformed {what} {path}: {str(exc).splitlines()[0]}") from exc


def load_hyperparams(path: str | Path, env_id: str) -> dict[str, Any]:
    data = read_yaml(path)
    if not isinstance(data, dict) or env_id not in data or not isinstance(data[env_id], dict):
        raise ConfigError(f"config {path} has no mapping for env id {env_id!r}")
    return dict(data[env_id])


def apply_overrides(hyper: dict[str, Any], pairs: list[str]) -> dict[str, Any]:
    """`-p key=value` overrides; values parse as YAML scalars (`-p learning_rate=1e-4`, `-p n_epochs=3`)."""
    hyper = dict(hyper)
    for pair in pairs:
        if "=" not in pair:
            raise ConfigError(f"-p expects key=value, got {pair!r}")
        key, value = pair.split("=", 1)
        try:
            hyper[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise ConfigError(f"-p {key}: cannot parse {value!r}") from exc
    return hyper


def parse_env_kwargs(pairs: list[str] | None, env_id: str) -> dict[str, Any]:
    """``--env-kwargs obs_mode=pixels action_mode=velocity``: YAML scalars by name, checked against the env's
    configuration (an unknown name or bad value is a ConfigError naming it)."""
    kwargs: dict[str, Any] = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--env-kwargs expects name=value, got {pair!r}")
        try:
            kwargs[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise ConfigError(f"--env-kwargs {key}: cannot parse {value!r}") from exc
    check_env_kwargs(kwargs, env_id)
    return kwargs


def check_env_kwargs(kwargs: dict[str, Any], env_id: str) -> None:
    from envs.hunt import HuntConfig

    if env_id not in TIER_OF:
        raise ConfigError(f"unknown env id {env_id!r}; choose one of {sorted(TIER_OF)}")
    try:
        HuntConfig.from_kwargs(TIER_OF[env_id], **kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"--env-kwargs: {exc}") from exc


def check_hyperparams(algo: str, hyper: dict[str, Any]) -> None:
    """Every SB3 argument must be one the algorithm's constructor takes (caught before any training starts)."""
    set_by_train = {"policy", "env", "device", "seed", "verbose", "tensorboard_log"}  # train.py passes these
    accepted = {p for p in inspect.signature(ALGOS[algo]).parameters if not p.startswith("_")} - set_by_train
    unknown = sorted(set(hyper) - set(RUN_KEYS) - accepted)
    if unknown:
        raise ConfigError(f"unknown hyperparameter {unknown[0]!r} for {algo}; {ALGOS[algo].__name__} takes "
                          f"{', '.join(sorted(accepted))}")
    check_values(hyper)
    if "normalize" in hyper:
        normalize_kwargs(hyper["normalize"])
    sb3_kwargs(hyper)  # activation names


def _number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and np.isfinite(x)


# the ranges SB3 would only reject deep inside (an assertion, a negative tensor dimension) or never
_POSITIVE = ("learning_rate", "max_grad_norm", "clip_range")
_POSITIVE_INT = ("n_steps", "batch_size", "n_epochs", "buffer_size")
_NON_NEGATIVE = ("vf_coef",)
_UNIT = ("gamma", "gae_lambda", "tau")  # in (0, 1]


def check_values(hyper: dict[str, Any]) -> None:
    """Each hyperparameter's value in its range, or a ConfigError naming it (before anything is built)."""
    def bad(key: str, need: str) -> ConfigError:
        return ConfigError(f"{key} must be {need}, got {hyper[key]!r}")

    for key in _POSITIVE:
        if key in hyper and not (_number(hyper[key]) and hyper[key] > 0):
            raise bad(key, "a positive number")
    for key in _POSITIVE_INT:
        if key in hyper and not (isinstance(hyper[key], int) and not isinstance(hyper[key], bool) and hyper[key] >= 1):
            raise bad(key, "a positive integer")
    for key in _NON_NEGATIVE:
        if key in hyper and not (_number(hyper[key]) and hyper[key] >= 0):
            raise bad(key, "a number >= 0")
    for key in _UNIT:
        if key in hyper and not (_number(hyper[key]) and 0 < hyper[key] <= 1):
            raise bad(key, "a number in (0, 1]")
    if "learning_starts" in hyper and not (isinstance(hyper["learning_starts"], int) and hyper["learning_starts"] >= 0):
        raise bad("learning_starts", "an integer >= 0")
    if "gradient_steps" in hyper and not (isinstance(hyper["gradient_steps"], int)
                                          and (hyper["gradient_steps"] >= 1 or hyper["gradient_steps"] == -1)):
        raise bad("gradient_steps", "an integer >= 1 (or -1: as many as env steps)")
    if "train_freq" in hyper:
        tf = hyper["train_freq"]
        unit = isinstance(tf, list) and len(tf) == 2 and tf[1] in ("step", "episode")
        n = tf[0] if unit else tf
        if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
            raise bad("train_freq", "a positive integer or [n, 'step' | 'episode']")
    if "ent_coef" in hyper:
        ec = hyper["ent_coef"]
        if not ((_number(ec) and ec >= 0) or (isinstance(ec, str) and ec.startswith("auto"))):
            raise bad("ent_coef", "a number >= 0 (or 'auto' for SAC)")
    if not isinstance(hyper.get("policy_kwargs") or {}, dict):
        raise bad("policy_kwargs", "a mapping (policy_kwargs: {net_arch: [64, 64]})")
    arch = (hyper.get("policy_kwargs") or {}).get("net_arch")
    if arch is not None:
        layers = [arch] if isinstance(arch, list) else list(arch.values()) if isinstance(arch, dict) else None
        if not layers or not all(isinstance(lay, list) and all(isinstance(u, int) and not isinstance(u, bool)
                                                                 and u >= 1 for u in lay) for lay in layers):
            raise ConfigError(f"policy_kwargs.net_arch must be a list of positive layer widths (or a dict of "
                              f"them, e.g. {{pi: [64, 64], vf: [64, 64]}}), got {arch!r}")


def sb3_kwargs(hyper: dict[str, Any]) -> dict[str, Any]:
    """The SB3 constructor arguments: everything but the run keys, activation names resolved."""
    kwargs = {k: v for k, v in hyper.items() if k not in RUN_KEYS}
    pk = dict(kwargs.get("policy_kwargs") or {})
    if "activation_fn" in pk:
        name = pk["activation_fn"]
        if name not in ACTIVATIONS:
            raise ConfigError(f"policy_kwargs.activation_fn must be one of {sorted(ACTIVATIONS)}, got {name!r}")
        pk["activation_fn"] = ACTIVATIONS[name]
    if pk:
        kwargs["policy_kwargs"] = pk
    return kwargs


def normalize_kwargs(normalize: bool | dict[str, Any]) -> dict[str, bool]:
    """The ``normalize`` hyperparameter as VecNormalize keywords: ``true`` (observations only, as every
    committed run) or the RL Zoo's mapping ``{norm_obs: true, norm_reward: false}``."""
    if isinstance(normalize, bool):
        return {"norm_obs": normalize, "norm_reward": False}
    if not isinstance(normalize, dict) or set(normalize) - {"norm_obs", "norm_reward"} or not all(
            isinstance(v, bool) for v in normalize.values()):
        raise ConfigError(f"normalize must be true/false or {{norm_obs: bool, norm_reward: bool}}, got {normalize!r}")
    return {"norm_obs": normalize.get("norm_obs", True), "norm_reward": normalize.get("norm_reward", False)}


def make_vec_env(env_id: str, n_envs: int, seed: int, normalize: bool, stats: str | Path | None = None,
                 training: bool = True, **env_kwargs: Any):
    """VecNormalize(VecMonitor(EnvTimer(HuntSB3VecEnv))) for ``env_id``; ``stats`` loads saved normalization
    (EnvTimer counts the seconds spent stepping the env, for the training profile)."""
    if env_id not in TIER_OF:
        raise ConfigError(f"unknown env id {env_id!r}; choose one of {sorted(TIER_OF)}")
    tier = TIER_OF[env_id]
    from .train_callbacks import EnvTimer

    venv = VecMonitor(EnvTimer(HuntSB3VecEnv(n_envs, scenario=tier, seed=seed, **env_kwargs)),
                      info_keywords=("captures", "insects_spawned", "energy", "first_capture_step"))
    if stats is not None and Path(stats).is_file():
        try:
            venv = VecNormalize.load(str(stats), venv)
        except Exception as exc:  # truncated or foreign pickle, or statistics of another observation shape
            raise ConfigError(f"cannot load the VecNormalize statistics {stats}: {type(exc).__name__}: {exc}") from exc
        venv.training = training
        if not training:
            venv.norm_reward = False
    elif normalize:
        venv = VecNormalize(venv, **normalize_kwargs(normalize), training=training)
    return venv


def model_config(path: Path) -> dict[str, Any]:
    """A model's run config (config.yaml beside it, or <stem>.config.yaml); {} when there is none."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"model not found: {path}")
    cfg_path = PolicyAgent.beside(path, "config.yaml")
    if not cfg_path.is_file():
        return {}
    cfg = read_yaml(cfg_path, "model config")
    if not isinstance(cfg, dict):
        raise ConfigError(f"malformed model config {cfg_path}: not a mapping")
    return cfg


def model_algo(path: Path, cfg: dict[str, Any] | None = None) -> str:
    """The algorithm that wrote a model zip: its run config's, else the zip's own record (SB3's ``data``)."""
    import json
    import zipfile

    path = Path(path)
    if not zipfile.is_zipfile(path):
        raise ConfigError(f"{path} is not a model zip (truncated, empty or another kind of file)")
    try:
        with zipfile.ZipFile(path) as z:
            data = json.loads(z.read("data"))
    except (KeyError, ValueError, zipfile.BadZipFile, OSError) as exc:
        raise ConfigError(f"{path} is not a Stable-Baselines3 model zip (no readable 'data' record)") from exc
    algo = (cfg or {}).get("algo")
    if algo is None:
        module = str((data.get("policy_class") or {}).get("__module__", ""))
        found = [name for name in ALGOS if f".{name}." in module]
        algo = found[0] if found else "ppo" if "clip_range" in data else None
    if algo not in ALGOS:
        raise ConfigError(f"cannot tell the algorithm of {path}; known: {sorted(ALGOS)}")
    return algo


class PolicyAgent:
    """A trained SB3 model (with its VecNormalize statistics) as an agent with `predict`."""

    def __init__(self, model: BaseAlgorithm, obs_rms: Any | None, clip_obs: float = 10.0,
                 epsilon: float = 1e-8) -> None:
        self.model, self.obs_rms, self.clip_obs, self.epsilon = model, obs_rms, clip_obs, epsilon

    @staticmethod
    def beside(path: Path, name: str) -> Path:
        """``<stem>.<name>`` (models/ppo-standard.config.yaml) if present, else ``<name>`` (a run dir's)."""
        own = path.with_name(f"{path.stem}.{name}")
        return own if own.is_file() else path.with_name(name)

    @classmethod
    def load(cls, path: str | Path) -> PolicyAgent:
        """From a model zip; its config and VecNormalize statistics beside it are found from the path."""
        path = Path(path)
        cfg = model_config(path)
        algo = model_algo(path, cfg)
        try:
            model = ALGOS[algo].load(str(path), device="cpu")
        except Exception as exc:  # a zip SB3 cannot read: say which file, not where deep inside it failed
            raise ConfigError(f"cannot load {path} as a {algo} model: {type(exc).__name__}: {exc}") from exc
        obs_rms = None
        stats = cls.beside(path, "vecnormalize.pkl")
        if not stats.is_file() and (cfg.get("hyperparams") or {}).get("normalize", False):
            raise ConfigError(f"{path} was trained on normalized observations ({cls.beside(path, 'config.yaml')}) "
                              f"but its VecNormalize statistics are missing: put {stats.name} beside it")
        if stats.is_file():
            import pickle

            try:
                with stats.open("rb") as fh:
                    obs_rms = pickle.load(fh).obs_rms
            except Exception as exc:
                raise ConfigError(f"cannot read the VecNormalize statistics {stats}: {type(exc).__name__}") from exc
            shape = getattr(model.observation_space, "shape", None)
            if getattr(obs_rms, "mean", None) is None or np.shape(obs_rms.mean) != shape:
                raise ConfigError(f"the VecNormalize statistics {stats} do not fit {path} (observation shape "
                                  f"{np.shape(getattr(obs_rms, 'mean', None))} vs {shape})")
        return cls(model, obs_rms)

    def check_spaces(self, env: Any, label: str, env_id: str) -> None:
        """ConfigError unless the model's observation and action spaces are the env's (one env's spaces)."""
        for what, mine, theirs in (("observation", self.model.observation_space, env.single_observation_space),
                                   ("action", self.model.action_space, env.single_action_space)):
            if mine != theirs:
                raise ConfigError(f"{label} was trained on {what}s {mine}, but {env_id} gives {theirs} (a different "
                                  "obs_mode or action_mode? evaluate.py --env-kwargs sets them)")

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        if self.obs_rms is not None:
            obs = np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                          -self.clip_obs, self.clip_obs)
        action, state = self.model.predict(obs.astype(np.float32), state, episode_start, deterministic)
        return action, state

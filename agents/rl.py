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


def check_hyperparams(algo: str, hyper: dict[str, Any]) -> None:
    """Every SB3 argument must be one the algorithm's constructor takes (caught before any training starts)."""
    set_by_train = {"policy", "env", "device", "seed", "verbose", "tensorboard_log"}  # train.py passes these
    accepted = {p for p in inspect.signature(ALGOS[algo]).parameters if not p.startswith("_")} - set_by_train
    unknown = sorted(set(hyper) - set(RUN_KEYS) - accepted)
    if unknown:
        raise ConfigError(f"unknown hyperparameter {unknown[0]!r} for {algo}; {ALGOS[algo].__name__} takes "
                          f"{', '.join(sorted(accepted))}")
    sb3_kwargs(hyper)  # activation names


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


def make_vec_env(env_id: str, n_envs: int, seed: int, normalize: bool, stats: str | Path | None = None,
                 training: bool = True, **env_kwargs: Any):
    """VecNormalize(VecMonitor(HuntSB3VecEnv)) for ``env_id``; ``stats`` loads saved normalization."""
    if env_id not in TIER_OF:
        raise ConfigError(f"unknown env id {env_id!r}; choose one of {sorted(TIER_OF)}")
    tier = TIER_OF[env_id]
    venv = VecMonitor(HuntSB3VecEnv(n_envs, scenario=tier, seed=seed, **env_kwargs),
                      info_keywords=("captures", "insects_spawned", "energy", "first_capture_step"))
    if stats is not None and Path(stats).is_file():
        venv = VecNormalize.load(str(stats), venv)
        venv.training = training
        if not training:
            venv.norm_reward = False
    elif normalize:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=False, training=training)
    return venv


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
        if not path.is_file():
            raise ConfigError(f"model not found: {path}")
        cfg_path = cls.beside(path, "config.yaml")
        algo, cfg = None, {}
        if cfg_path.is_file():
            cfg = yaml.safe_load(cfg_path.read_text()) or {}
            algo = cfg.get("algo")
        if algo is None:  # fall back to the file name: ppo-standard.zip
            algo = path.stem.split("-")[0].lower()
        if algo not in ALGOS:
            raise ConfigError(f"cannot tell the algorithm of {path} (no config.yaml beside it)")
        model = ALGOS[algo].load(str(path), device="cpu")
        obs_rms = None
        stats = cls.beside(path, "vecnormalize.pkl")
        if not stats.is_file() and (cfg.get("hyperparams") or {}).get("normalize", False):
            raise ConfigError(f"{path} was trained on normalized observations ({cfg_path}) but its VecNormalize "
                              f"statistics are missing: put {stats.name} beside it")
        if stats.is_file():
            import pickle

            with stats.open("rb") as fh:
                norm = pickle.load(fh)
            obs_rms = norm.obs_rms
        return cls(model, obs_rms)

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: np.ndarray | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        if self.obs_rms is not None:
            obs = np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                          -self.clip_obs, self.clip_obs)
        action, state = self.model.predict(obs.astype(np.float32), state, episode_start, deterministic)
        return action, state

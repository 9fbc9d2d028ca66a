"""Learned hunters: a trained Stable-Baselines3 model (with its VecNormalize statistics) as an agent.

SB3 is wrapped, not subclassed: `ALGO_NAMES` are the algorithms a model may come from and `algo_class` gives
its class (PPO and SAC from stable-baselines3, TQC and CrossQ from sb3-contrib). Only loading a model imports
torch, so the servo and random hunters never do.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .errors import ConfigError

ALGO_NAMES = ("ppo", "sac", "tqc", "crossq")
OFF_POLICY = ("sac", "tqc", "crossq")  # they learn from a replay buffer, saved with each checkpoint


def algo_class(name: str):
    """The SB3 (or sb3-contrib) class for an algorithm name (imports torch)."""
    if name not in ALGO_NAMES:
        raise ConfigError(f"unknown algorithm {name!r}; choose one of {sorted(ALGO_NAMES)}")
    if name in ("tqc", "crossq"):
        from sb3_contrib import TQC, CrossQ

        return {"tqc": TQC, "crossq": CrossQ}[name]
    from stable_baselines3 import PPO, SAC

    return {"ppo": PPO, "sac": SAC}[name]


def load_model(algo: str, path: str | Path, **kwargs: Any) -> Any:
    """``algo_class(algo).load(path, **kwargs)``, without SB3's warning that a saved n-step replay buffer's
    ``n_steps`` "is ignored": the saved buffer keeps its n_steps and gamma (SB3 2.9 warns on every load)."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"`n_steps=\d+` is ignored because a custom `replay_buffer_class`")
        return algo_class(algo).load(str(path), **kwargs)


def read_yaml(path: str | Path, what: str = "config file") -> Any:
    """A YAML file's content; ConfigError (naming ``what`` and the path) when missing or malformed."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} not found: {path}")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"malformed {what} {path}: {str(exc).splitlines()[0]}") from exc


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
        found = [name for name in ALGO_NAMES if f".{name}." in module]
        algo = found[0] if found else "ppo" if "clip_range" in data else None
    if algo not in ALGO_NAMES:
        raise ConfigError(f"cannot tell the algorithm of {path}; known: {sorted(ALGO_NAMES)}")
    return algo


class PolicyAgent:
    """A trained SB3 model (with its VecNormalize statistics) as an agent with `predict`."""

    def __init__(self, model: Any, obs_rms: Any | None, clip_obs: float = 10.0,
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
            model = load_model(algo, path, device="cpu")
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
            _check_stats(obs_rms, model.observation_space, stats, path)
        return cls(model, obs_rms)

    def check_spaces(self, env: Any, label: str, env_id: str) -> None:
        """ConfigError unless the model's observation and action spaces are the env's (one env's spaces)."""
        for what, mine, theirs in (("observation", self.model.observation_space, env.single_observation_space),
                                   ("action", self.model.action_space, env.single_action_space)):
            if mine != theirs:
                raise ConfigError(f"{label} was trained on {what}s {mine}, but {env_id} gives {theirs} (a different "
                                  "obs_mode or action_mode? evaluate.py --env-kwargs sets them)")

    def predict(self, obs: np.ndarray | dict[str, np.ndarray], state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        if isinstance(obs, dict):  # pixels: the images stay uint8 (SB3's policy scales them), as in training
            rms = self.obs_rms if isinstance(self.obs_rms, dict) else {}
            obs = {k: self._normalized(v, rms[k]) if k in rms else v for k, v in obs.items()}
        else:
            obs = self._normalized(obs, self.obs_rms) if self.obs_rms is not None else obs.astype(np.float32)
        action, state = self.model.predict(obs, state, episode_start, deterministic)
        return action, state

    def _normalized(self, obs: np.ndarray, rms: Any) -> np.ndarray:
        """VecNormalize's observation transform with its saved statistics ``rms``."""
        return np.clip((obs - rms.mean) / np.sqrt(rms.var + self.epsilon), -self.clip_obs,
                       self.clip_obs).astype(np.float32)


def _mean_shape(rms: Any) -> tuple[int, ...] | None:
    """The shape of a RunningMeanStd's mean; None where there is no mean (not statistics at all)."""
    mean = getattr(rms, "mean", None)
    return None if mean is None else np.shape(mean)


def _check_stats(obs_rms: Any, space: Any, stats: Path, path: Path) -> None:
    """ConfigError unless the VecNormalize statistics fit the model's observations: one RunningMeanStd of the
    Box's shape, or (a Dict space) one per normalized key, of that key's shape."""
    if isinstance(obs_rms, dict):
        spaces = getattr(space, "spaces", None) or {}
        bad = {k: _mean_shape(v) for k, v in obs_rms.items() if k not in spaces or _mean_shape(v) != spaces[k].shape}
        if bad:
            raise ConfigError(f"the VecNormalize statistics {stats} do not fit {path} (keys and shapes {bad} vs "
                              f"{space})")
    elif _mean_shape(obs_rms) is None or _mean_shape(obs_rms) != getattr(space, "shape", None):
        raise ConfigError(f"the VecNormalize statistics {stats} do not fit {path} (observation shape "
                          f"{_mean_shape(obs_rms)} vs {getattr(space, 'shape', None)})")

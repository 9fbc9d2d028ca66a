"""The training env SB3 sees: VecNormalize(VecMonitor(EnvTimer(HuntSB3VecEnv))) for a registered id."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from agents.errors import ConfigError
from envs.hunt.sb3_vec import HuntSB3VecEnv
from envs.hunt.scenarios import TIER_OF

from .hyperparams import normalize_kwargs


def make_vec_env(env_id: str, n_envs: int, seed: int, normalize: bool, stats: str | Path | None = None,
                 training: bool = True, **env_kwargs: Any):
    """VecNormalize(VecMonitor(EnvTimer(HuntSB3VecEnv))) for ``env_id``: its registered keywords (the tier and
    the version's physics: `envs.hunt.scenarios.VERSIONS`) and time limit, then ``env_kwargs`` over them;
    ``stats`` loads saved normalization (EnvTimer counts the seconds spent stepping the env, for the training
    profile)."""
    if env_id not in TIER_OF:
        raise ConfigError(f"unknown env id {env_id!r}; choose one of {sorted(TIER_OF)}")
    from .train_callbacks import EnvTimer

    spec = gym.spec(env_id)
    kwargs = {**spec.kwargs, **env_kwargs}
    scenario = kwargs.pop("scenario")
    sb3 = HuntSB3VecEnv(n_envs, scenario=scenario, max_episode_steps=spec.max_episode_steps, seed=seed, **kwargs)
    venv = VecMonitor(EnvTimer(sb3),
                      info_keywords=("captures", "insects_spawned", "energy", "first_capture_step", "value_caught",
                                     "value_spawned", "debris_taken"))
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



"""Hyperparameters in YAML keyed by env id (RL Zoo style): loading, `-p` overrides, range checks, env kwargs.

Plain values only; `activation_fn`, when given, is a name from `ACTIVATIONS`; ``learning_rate`` and
``clip_range`` may be the Zoo's linear schedule, ``lin_<initial value>`` (decaying to 0 at the run's end). Every
check runs before any env or model is built and raises a ConfigError naming the parameter.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import envs  # noqa: F401  (registers the ids)
from agents.errors import ConfigError
from agents.policy import ALGO_NAMES, algo_class, read_yaml
from envs.hunt.scenarios import TIER_OF

ACTIVATION_NAMES = ("tanh", "relu", "elu")
# hyperparameters that are not SB3 arguments; env_kwargs (the Zoo's too) are the env keywords a recipe trains with
RUN_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "env_kwargs")
SEVERITY_KEYS = ("severity", "severity_levels")  # either one, given on the command line, replaces both a recipe's

__all__ = ["ALGO_NAMES", "ConfigError", "TIER_OF", "read_yaml"]


def load_hyperparams(path: str | Path, env_id: str) -> dict[str, Any]:
    """The file's mapping for ``env_id``; an assumption-ladder tier without its own entry trains with its base
    tier's at the same version (AmphibianHuntErratic-v2 with AmphibianHunt-v2's: the same body, time limit and
    observation)."""
    from envs.hunt.scenarios import SCENARIOS, version_of
    from envs.hunt.scenarios import env_id as tier_id

    data = read_yaml(path)
    key = env_id
    if isinstance(data, dict) and key not in data and key in TIER_OF and "base" in SCENARIOS[TIER_OF[key]]:
        key = tier_id(SCENARIOS[TIER_OF[key]]["base"], version_of(key))
    if not isinstance(data, dict) or key not in data or not isinstance(data[key], dict):
        raise ConfigError(f"config {path} has no mapping for env id {env_id!r}")
    return dict(data[key])


def parse_pairs(pairs: list[str] | None, flag: str, noun: str = "key") -> dict[str, Any]:
    """``name=value`` strings (-p, --env-kwargs) as a mapping; values parse as YAML scalars."""
    out: dict[str, Any] = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"{flag} expects {noun}=value, got {pair!r}")
        try:
            out[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise ConfigError(f"{flag} {key}: cannot parse {value!r}") from exc
    return out


def apply_overrides(hyper: dict[str, Any], pairs: list[str]) -> dict[str, Any]:
    """`-p key=value` overrides (`-p learning_rate=1e-4`, `-p n_epochs=3`)."""
    return {**hyper, **parse_pairs(pairs, "-p")}


def parse_env_kwargs(pairs: list[str] | None, env_id: str) -> dict[str, Any]:
    """``--env-kwargs obs_mode=pixels action_mode=velocity``, checked against the env's configuration (an
    unknown name or bad value is a ConfigError naming it)."""
    kwargs = parse_pairs(pairs, "--env-kwargs", "name")
    check_env_kwargs(kwargs, env_id)
    return kwargs


def check_env_kwargs(kwargs: dict[str, Any], env_id: str) -> None:
    from envs.hunt import HuntConfig

    if env_id not in TIER_OF:
        raise ConfigError(f"unknown env id {env_id!r}; choose one of {sorted(TIER_OF)}")
    try:
        rest = dict(kwargs)
        if "severity_levels" in rest:  # a training distribution over severities (`envs.hunt.levels`)
            from envs.hunt.levels import check_levels

            levels = check_levels(TIER_OF[env_id], rest.pop("severity_levels"))
            if "severity" in rest:
                raise ValueError("severity_levels replaces severity: give one of them")
            for s in levels:  # the other keywords must fit every level's world
                HuntConfig.from_kwargs(TIER_OF[env_id], severity=s, **rest)
        HuntConfig.from_kwargs(TIER_OF[env_id], **rest)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"--env-kwargs: {exc}") from exc


def merged_env_kwargs(recipe: Any, given: dict[str, Any], env_id: str) -> dict[str, Any]:
    """The env keywords a run trains with: its recipe's (``env_kwargs`` in the config file, e.g. a ladder tier's
    ``severity_levels``) under those given (``--env-kwargs``, a sweep configuration's), which win name by
    name; a given ``severity`` or ``severity_levels`` replaces the recipe's severity setting whole. A
    ConfigError names a recipe's bad entry."""
    if recipe is None:
        recipe = {}
    if not isinstance(recipe, dict):
        raise ConfigError(f"env_kwargs in the config must be a mapping of env keyword -> value, got {recipe!r}")
    try:
        check_env_kwargs(recipe, env_id)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("--env-kwargs: ", "the config's env_kwargs: ", 1)) from None
    if any(k in given for k in SEVERITY_KEYS):
        recipe = {k: v for k, v in recipe.items() if k not in SEVERITY_KEYS}
    merged = {**recipe, **given}
    check_env_kwargs(merged, env_id)
    return merged


def check_hyperparams(algo: str, hyper: dict[str, Any]) -> None:
    """Every SB3 argument must be one the algorithm's constructor takes (caught before any training starts)."""
    set_by_train = {"policy", "env", "device", "seed", "verbose", "tensorboard_log"}  # train.py passes these
    accepted = {p for p in inspect.signature(algo_class(algo)).parameters if not p.startswith("_")} - set_by_train
    unknown = sorted(set(hyper) - set(RUN_KEYS) - accepted)
    if unknown:
        raise ConfigError(f"unknown hyperparameter {unknown[0]!r} for {algo}; {algo_class(algo).__name__} takes "
                          f"{', '.join(sorted(accepted))}")
    check_values(hyper)
    if "normalize" in hyper:
        normalize_kwargs(hyper["normalize"])
    sb3_kwargs(hyper)  # activation names


def _number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and np.isfinite(x)


# the ranges SB3 would only reject deep inside (an assertion, a negative tensor dimension) or never
_POSITIVE = ("learning_rate", "max_grad_norm", "clip_range")
SCHEDULED = ("learning_rate", "clip_range")  # may be "lin_<v>": RL Zoo's linear schedule from v to 0
_POSITIVE_INT = ("n_steps", "batch_size", "n_epochs", "buffer_size")
_NON_NEGATIVE = ("vf_coef",)
_UNIT = ("gamma", "gae_lambda", "tau")  # in (0, 1]


def linear_start(value: Any) -> float | None:
    """The initial value of a Zoo linear schedule ``"lin_<v>"`` (v a positive finite number), else None."""
    if not isinstance(value, str) or not value.startswith("lin_"):
        return None
    try:
        v = float(value[4:])
    except ValueError:
        return None
    return v if np.isfinite(v) and v > 0 else None


def check_values(hyper: dict[str, Any]) -> None:
    """Each hyperparameter's value in its range, or a ConfigError naming it (before anything is built)."""
    def bad(key: str, need: str) -> ConfigError:
        return ConfigError(f"{key} must be {need}, got {hyper[key]!r}")

    for key in _POSITIVE:
        if key in SCHEDULED and isinstance(hyper.get(key), str):
            if linear_start(hyper[key]) is None:
                raise bad(key, "a positive number or a linear schedule 'lin_<positive number>' (e.g. lin_3e-4)")
        elif key in hyper and not (_number(hyper[key]) and hyper[key] > 0):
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
    for key in SCHEDULED:
        start = linear_start(kwargs.get(key))
        if start is not None:  # the Zoo's SimpleLinearSchedule: start x the progress remaining
            from stable_baselines3.common.utils import LinearSchedule

            kwargs[key] = LinearSchedule(start, 0.0, 1.0)
    pk = dict(kwargs.get("policy_kwargs") or {})
    if "activation_fn" in pk:
        name = pk["activation_fn"]
        if name not in ACTIVATION_NAMES:
            raise ConfigError(f"policy_kwargs.activation_fn must be one of {sorted(ACTIVATION_NAMES)}, got {name!r}")
        from torch import nn

        pk["activation_fn"] = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}[name]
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



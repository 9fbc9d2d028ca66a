"""The reachability bound of an evaluation's episodes (`envs.world.ceiling`: the fraction of their insects any
agent could catch, counted and by value), cached per env id and episodes, or why a tier has none (evading
insects; erratic paths that outrun the body)."""

from __future__ import annotations

import hashlib
from typing import Any

import gymnasium as gym
import numpy as np

import envs  # noqa: F401
from envs.creature import CreatureModel
from envs.hunt.introspect import hunt_batch, true_states
from envs.world import head_position
from envs.world.ceiling import BoundRefused, ReachModel, reachability

_BOUNDS: dict[str, tuple[np.ndarray, np.ndarray]] = {}


def bound_refusal(env: Any) -> str | None:
    """Why `episode_bounds` cannot bound this env's episodes, or None where its world is inside the bound's
    model: the model refuses evading insects (their paths depend on the agent:
    `envs.world.ceiling.EVASIVE_REFUSAL`), insects that outrun the body, a body without drag
    (`envs.world.ceiling.BoundRefused`). With erratic flight `episode_bounds` may still refuse the speeds some
    episode's own paths reach."""
    config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
    try:
        ReachModel.from_config(config, max_episode_steps=1)  # its refusals do not depend on the horizon
    except BoundRefused as exc:
        return str(exc)
    return None


def has_bound(env: Any) -> bool:
    """Whether `episode_bounds` can bound this env's episodes (`bound_refusal`)."""
    return bound_refusal(env) is None


def episode_bounds(env: Any, env_id: str) -> np.ndarray:
    """(E, 3) per episode of a freshly reset (native vector) env: insects spawned, the most any agent could
    catch, and those catchable one at a time (`envs.world.ceiling`, over the registered time limit). Cached
    by the episodes' first states, so every agent of a report shares one computation. A ValueError where
    the bound's model refuses the world (`bound_refusal`)."""
    return _episode_reach(env, env_id)[0]


def episode_value_bounds(env: Any, env_id: str) -> np.ndarray:
    """(E, 2) per episode of a freshly reset (native vector) env: the value of its insects and the most value
    any agent could catch (`envs.world.ceiling.reachability_values`; the counts where every insect is worth
    1). Cached with `episode_bounds`."""
    return _episode_reach(env, env_id)[1]


def _episode_reach(env: Any, env_id: str) -> tuple[np.ndarray, np.ndarray]:
    """(`episode_bounds`, `episode_value_bounds`), one computation, cached."""
    S = true_states(env)
    config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
    model = ReachModel.from_config(config, gym.spec(env_id).max_episode_steps)
    # erratic flight: the bound flies the insects on the episodes' own draws (replayed, the env's untouched)
    noise = hunt_batch(env)[1].flight_noise(range(len(S)), model.steps) if model.erratic else None
    key = repr(model) + S[["pos", "vel", "alive", "q", "value"]].tobytes().hex()
    if noise is not None:
        key += hashlib.sha256(noise.tobytes()).hexdigest()
    if key not in _BOUNDS:
        if len(_BOUNDS) > 64:
            _BOUNDS.clear()
        head = head_position(CreatureModel(config.creature), S["q"])
        alive = S["alive"].astype(bool)
        _BOUNDS[key] = reachability(model, S["pos"], S["vel"], alive, head, S["value"], noise)
    return _BOUNDS[key]

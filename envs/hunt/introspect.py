"""What an agent or a bound may read off an AmphibianHunt env, wrapped or not, single or native vector: its
config, its state batch and the time limit. One home for the env's introspection (`agents.servo`,
`agents.oracle`, the evaluation's bounds).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .config import HuntConfig


def hunt_config(env: Any) -> tuple[HuntConfig, int]:
    """The HuntConfig and number of envs behind a (wrapped) single or vector env."""
    for obj in (env, getattr(env, "unwrapped", None), getattr(env, "env", None)):
        if obj is not None and isinstance(getattr(obj, "config", None), HuntConfig):
            return obj.config, int(getattr(obj, "num_envs", 1))
    raise ValueError("VisualServoAgent.from_env needs an AmphibianHunt env (HuntingEnv or HuntingVectorEnv)")


def hunt_batch(env: Any):
    """(owner, HuntBatch) of a (wrapped) single or native vector env: the env object that holds the batch."""
    for obj in (env, getattr(env, "unwrapped", None), getattr(env, "env", None), getattr(env, "venv", None)):
        batch = getattr(obj, "_batch", None)
        if batch is not None and hasattr(batch, "batches"):  # severity_levels: one world per level
            raise ValueError("OracleAgent and the bound need one severity: make the env with severity=, not "
                             "severity_levels=")
        if batch is not None and hasattr(batch, "S"):
            return obj, batch
    raise ValueError("OracleAgent needs an AmphibianHunt env (HuntingEnv or HuntingVectorEnv, wrapped or not)")


def true_states(env: Any) -> np.ndarray:
    """The live (B,) state records of a (wrapped) single or native vector env (`envs.hunt.core.state_dtype`:
    q, qd, pos, vel, alive, t, ...): the array the env steps in place, so it always holds the current state."""
    return hunt_batch(env)[1].S


def episode_limit(env: Any) -> int | None:
    """The episode's time limit in steps of a (wrapped) single or native vector env (its TimeLimit, its
    spec, or its tier's registration), or None: a task parameter the planners may read, not insect state."""
    owner, _ = hunt_batch(env)
    steps = getattr(owner, "max_episode_steps", None)
    if steps is None:
        spec = getattr(env, "spec", None) or getattr(owner, "spec", None)
        steps = getattr(spec, "max_episode_steps", None)
    if steps is None and getattr(owner, "scenario", None) is not None:
        from .scenarios import SCENARIOS

        steps = SCENARIOS.get(owner.scenario, {}).get("max_episode_steps")
    return None if steps is None else int(steps)

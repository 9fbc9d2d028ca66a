"""Compile the numba kernels into their on-disk cache once, before many processes need them.

A fresh checkout has no compiled kernels: the first reset and step compile the fused core (about 90 s on one
core of the reference machine), and every process that starts before the cache is written (each test worker,
each CLI a test launches, each Ray trial) compiles it again. ``make test`` runs this first, so the suite's
processes all load the cache instead. Warm, it takes a few seconds.

    python -m pipeline.warm_cache
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

OBS_MODES = ("features", "measurements", "pixels", "state")


def warm() -> float:
    """Run a few steps through each kernel family: the env in every observation mode, the servo (both
    trackers), the oracle and the reachability bound. Returns the seconds it took. (A config with another
    ``max_insects`` has another state record type, which numba compiles anew.)"""
    import envs  # noqa: F401  (registers the ids)
    from pipeline.evaluation import evaluate_agent, parse_agents

    start = time.perf_counter()
    for mode in OBS_MODES:
        env = gym.make("AmphibianHuntForage-v1", obs_mode=mode)
        env.reset(seed=0)
        for _ in range(3):
            env.step(np.zeros(env.action_space.shape, env.action_space.dtype))
        env.close()
    for spec in parse_agents("servo,servo:imm+value,oracle"):
        evaluate_agent(spec, "AmphibianHuntForage-v1", 1, 0)
    return time.perf_counter() - start


if __name__ == "__main__":
    print(f"numba kernels compiled or loaded in {warm():.1f} s")

"""The floor of every table: uniform random actions from a seeded numpy Generator."""

from __future__ import annotations

import numpy as np

from envs.creature.params import N_DOF


class RandomAgent:
    """Uniform random actions from a seeded Generator."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        n = obs.shape[0] if obs.ndim > 1 else 1
        a = self.rng.uniform(-1, 1, (n, N_DOF)).astype(np.float32)
        return (a if obs.ndim > 1 else a[0]), state

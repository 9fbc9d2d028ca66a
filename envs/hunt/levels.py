"""`SeverityLevels`: a ladder tier's envs, each episode at a severity drawn anew (domain randomization).

Training over a ladder tier's whole severity range (the benchmark's third robustness regime) needs every episode
to draw its severity. One `HuntBatch` per level (all of the same record types, so no new compilation) holds
the N envs; an env lives in the batch of its episode's level and only that batch steps it (`HuntBatch.step`'s
``active``), so the fused kernel still does all the work. At each reset the env's own Generator first draws
its level (uniform over ``levels``), then the episode exactly as a fixed-severity env at that level draws it.
The composite quacks like a `HuntBatch` for `envs.hunt.vector.HuntingVectorEnv`: ``S`` is a gathered copy of
each env's record, refreshed after every reset and step (so, unlike a plain batch's, it is not the array the
kernel steps: the oracle needs a fixed severity). ``HuntingVectorEnv(..., severity_levels=[0, 0.5, 1])``,
``gym.make(id, severity_levels=...)`` (a `HuntingEnv`: what the RL Zoo builds from a recipe's ``env_kwargs``);
``train.py --env-kwargs severity_levels=[0,0.25,0.5,0.75,1]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from .batch import HuntBatch
from .config import HuntConfig
from .scenarios import LADDER, check_severity


def check_levels(scenario: str, levels: Any) -> tuple[float, ...]:
    """The severities as floats, or a ValueError naming ``severity_levels``."""
    if scenario not in LADDER:
        raise ValueError(f"severity_levels applies to the ladder tiers only ({', '.join(LADDER)}), not {scenario!r}")
    if isinstance(levels, str | bytes) or not hasattr(levels, "__len__") or len(levels) < 1:
        raise ValueError(f"severity_levels must be a non-empty list of severities in [0, 1], got {levels!r}")
    try:
        return tuple(check_severity(scenario, s) for s in levels)
    except ValueError as exc:
        raise ValueError(f"severity_levels: {exc}") from exc


class SeverityLevels:
    def __init__(self, scenario: str, n: int, levels: Any, **kwargs: Any) -> None:
        if "severity" in kwargs:
            raise ValueError("severity_levels replaces severity: give one of them")
        self.levels = check_levels(scenario, levels)
        self.batches = [HuntBatch(HuntConfig.from_kwargs(scenario, severity=s, **kwargs), n) for s in self.levels]
        self.config = self.batches[int(np.argmax(self.levels))].config  # the harshest level's, for its limits
        self.n = n
        self.level = np.zeros(n, dtype=np.int64)  # each env's level this episode
        self.S = self.batches[0].S.copy()

    def observation_space(self) -> gym.Space:
        return self.batches[0].observation_space()  # every level's is the same (the tier's K and modes)

    @staticmethod
    def action_space() -> gym.spaces.Box:
        return HuntBatch.action_space()

    def _rows(self, idx: np.ndarray) -> list[tuple[HuntBatch, np.ndarray]]:
        """(batch, the envs of idx at its level) per level that has any."""
        out = []
        for lv, batch in enumerate(self.batches):
            rows = idx[self.level[idx] == lv]
            if rows.size:
                out.append((batch, rows))
        return out

    def _gather(self, idx: np.ndarray) -> None:
        for batch, rows in self._rows(idx):
            self.S[rows] = batch.S[rows]

    def reset(self, idx: Sequence[int], rngs: Sequence[np.random.Generator]) -> None:
        """Reset the envs ``idx``, env idx[i] first drawing its level from rngs[i], then its episode."""
        idx = np.asarray(idx, dtype=np.int64)
        for b, rng in zip(idx, rngs, strict=True):
            self.level[b] = rng.integers(len(self.levels))
        by_env = dict(zip(idx.tolist(), rngs, strict=True))
        for batch, rows in self._rows(idx):
            batch.reset(rows, [by_env[int(b)] for b in rows])
        self._gather(idx)

    def step(self, actions: np.ndarray, rngs: Sequence[np.random.Generator],
             active: np.ndarray | None = None) -> None:
        active = np.ones(self.n, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        for lv, batch in enumerate(self.batches):
            mask = active & (self.level == lv)
            if mask.any():
                batch.step(actions, rngs, mask)
        self._gather(np.flatnonzero(active))

    def terminated(self) -> np.ndarray:
        return HuntBatch.terminated(self)

    @property
    def stats(self) -> np.ndarray:
        return self.S["stats"]

    @property
    def rew(self) -> np.ndarray:
        return self.S["rew"]

    def result_one(self, b: int) -> tuple[float, bool, dict[str, float | int | bool]]:
        """`HuntBatch.result_one` (the single env's step), with the episode's ``severity``."""
        reward, terminated, info = HuntBatch.result_one(self, b)
        info["severity"] = float(self.levels[self.level[b]])
        return reward, terminated, info

    info_one = HuntBatch.info_one

    def observations(self, idx: slice | np.ndarray = slice(None)):
        rows = np.atleast_1d(np.arange(self.n)[idx])
        parts = []
        for lv, batch in enumerate(self.batches):
            where = np.flatnonzero(self.level[rows] == lv)  # positions in rows, whatever their order
            if where.size:
                parts.append((where, batch.observations(rows[where])))
        if not parts:  # nothing asked: the empty shape
            return self.batches[0].observations(rows)
        first = parts[0][1]
        if isinstance(first, dict):
            out = {k: np.empty((len(rows), *v.shape[1:]), dtype=v.dtype) for k, v in first.items()}
            for where, obs in parts:
                for k in out:
                    out[k][where] = obs[k]
            return out
        out = np.empty((len(rows), *first.shape[1:]), dtype=first.dtype)
        for where, obs in parts:
            out[where] = obs
        return out

    def infos(self, idx: slice | np.ndarray = slice(None)) -> dict[str, np.ndarray]:
        info = HuntBatch.infos(self, idx)
        info["severity"] = np.asarray(self.levels)[self.level[idx]]
        return info

    def flight_noise(self, idx: Sequence[int], steps: int) -> np.ndarray:
        raise ValueError("severity_levels: the reachability bound needs one severity (evaluate at a fixed one)")

"""Aggregate metrics over runs with stratified bootstrap intervals, after rliable (Agarwal et al., 2021).

Scores come as one array per task (env id): one score per run (seed), here the run's capture rate averaged
over its evaluation episodes, already in [0, 1], so no normalization is needed. The interquartile mean (IQM)
is the mean of the middle 50 % of all runs x tasks (``scipy.stats.trim_mean(x, 0.25)``: int(n/4) cut from
each end). Intervals resample runs with replacement within each task (stratified) and take percentiles of
the statistic; tasks may hold different numbers of runs (a failed trial leaves a hole).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

Statistic = Callable[[np.ndarray], np.ndarray]  # (reps, n) -> (reps,)


def _trimmed(x: np.ndarray, cut: float) -> np.ndarray:
    n = x.shape[-1]
    k = int(cut * n)
    return np.sort(x, axis=-1)[..., k:n - k].mean(axis=-1)


def iqm(x: np.ndarray) -> np.ndarray:
    """Interquartile mean along the last axis."""
    return _trimmed(np.asarray(x, dtype=float), 0.25)


def mean(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=float).mean(axis=-1)


def median(x: np.ndarray) -> np.ndarray:
    return np.median(np.asarray(x, dtype=float), axis=-1)


def optimality_gap(x: np.ndarray, target: float = 1.0) -> np.ndarray:
    """How far runs fall short of ``target`` on average (scores above it count as reaching it)."""
    return np.maximum(target - np.asarray(x, dtype=float), 0.0).mean(axis=-1)


METRICS: dict[str, Statistic] = {"iqm": iqm, "mean": mean, "median": median, "optimality_gap": optimality_gap}


def stratified_bootstrap_ci(scores_by_task: Sequence[np.ndarray], statistic: Statistic, reps: int = 5000,
                            seed: int = 0, confidence: float = 0.95) -> tuple[float, float, float]:
    """(point estimate, low, high) of ``statistic`` over all runs of all tasks, percentile interval."""
    tasks = [np.asarray(s, dtype=float).ravel() for s in scores_by_task]
    if not tasks or any(t.size == 0 for t in tasks):
        raise ValueError("scores_by_task: every task needs at least one score")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if reps < 1:
        raise ValueError(f"reps must be >= 1, got {reps}")
    rng = np.random.default_rng(seed)
    point = float(statistic(np.concatenate(tasks)[None, :])[0])
    resampled = np.concatenate([t[rng.integers(0, t.size, (reps, t.size))] for t in tasks], axis=1)
    values = statistic(resampled)
    alpha = (1 - confidence) / 2
    lo, hi = np.percentile(values, [100 * alpha, 100 * (1 - alpha)])
    return point, float(lo), float(hi)


def aggregate(scores_by_task: Sequence[np.ndarray], reps: int = 5000, seed: int = 0) -> dict[str, list[float]]:
    """Every metric of METRICS as [estimate, low, high]."""
    return {name: list(stratified_bootstrap_ci(scores_by_task, f, reps, seed)) for name, f in METRICS.items()}

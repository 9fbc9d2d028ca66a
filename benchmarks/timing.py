"""Shared timing helper for the benchmark scripts (machines here are noisy: take the best of several)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def best_of(fn: Callable[[], object], calls: int, repeats: int = 7) -> float:
    """Seconds per call, the best of ``repeats`` timings of ``calls`` calls, after one warm-up call."""
    fn()
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t) / calls)
    return best

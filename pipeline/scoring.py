"""How the benchmark scores a row: a tier's score (the capture rate, or the value rate where insects' values
differ), normalized by the reachability bound of the same episodes; IQM intervals over seeds (rliable's
stratified bootstrap, one task); the probability of improvement over the best classical hunter; the verdict
(beats, ties, loses) with its margin in fractions of the ceiling."""

from __future__ import annotations

from typing import Any

import numpy as np

from envs.hunt import HuntConfig
from envs.hunt.scenarios import DEFAULT_SEVERITY, LADDER, TIER_OF

from .stats import iqm, stratified_bootstrap_ci

REFERENCES = ("oracle", "classical", "random")  # "classical": the tier's BEST_CLASSICAL


MODE_KEYS = ("obs_mode", "action_mode", "reward_mode")  # env keywords that leave the world (the episodes) alone


MIN_SEEDS_FOR_VERDICT = 3  # fewer runs give no interval worth a verdict


def world_kwargs(env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The env keywords that change the world (severity, say), not how an agent sees or drives it: the
    references play a run's episodes with these."""
    return {k: v for k, v in (env_kwargs or {}).items() if k not in MODE_KEYS}


def tier_severity(env_id: str, env_kwargs: dict[str, Any] | None = None) -> float | None:
    """The severity an env id runs at with these keywords: a ladder tier's (default `DEFAULT_SEVERITY`), None
    on a base tier."""
    tier = TIER_OF[env_id]
    if tier not in LADDER:
        return None
    return float((env_kwargs or {}).get("severity", DEFAULT_SEVERITY))


def has_values(env_id: str, world: dict[str, Any] | None = None) -> bool:
    """Whether the tier's insects differ in value with these world keywords (its score is then the value
    rate)."""
    return HuntConfig.from_kwargs(TIER_OF[env_id], **(world or {})).world.prey_kinds


def tier_score(row: dict[str, Any], env_id: str, world: dict[str, Any] | None = None) -> tuple[float, float | None]:
    """(score, normalized score) of an evaluation row: value figures on a valued tier, capture figures else."""
    if has_values(env_id, world):
        return row["value_rate"], row["normalized_value_rate"]
    return row["capture_rate"], row["normalized_capture_rate"]


def score_cis(row: dict[str, Any], env_id: str, world: dict[str, Any] | None) -> tuple[list, list]:
    """The 95 % intervals (over episodes) of `_score`'s two figures."""
    if has_values(env_id, world):
        return row["value_rate_ci95"], row["normalized_value_rate_ci95"]
    return row["capture_rate_ci95"], row["normalized_capture_rate_ci95"]


def probability_of_improvement(scores: np.ndarray, reference: float, reps: int = 5000,
                               seed: int = 0) -> list[float]:
    """[P, low, high]: the share of runs scoring above ``reference`` (ties count half), with a 95 % percentile
    bootstrap over runs."""
    scores = np.asarray(scores, dtype=float)

    def share(tasks):
        x = np.asarray(tasks[0])
        return ((x > reference) + 0.5 * (x == reference)).mean(axis=-1)

    return list(stratified_bootstrap_ci([scores], share, reps, seed))


def iqm_ci(x: np.ndarray, reps: int, seed: int) -> list[float]:
    return list(stratified_bootstrap_ci([x], iqm, reps, seed))


def verdict(learned: dict[str, Any], classical: dict[str, Any]) -> str:
    """'beats', 'ties' or 'loses' (the probability of improvement's interval against 0.5), and by how much of
    the ceiling (normalized scores); no verdict from fewer than `MIN_SEEDS_FOR_VERDICT` runs."""
    lo, hi = learned["probability_of_improvement_ci95"]
    word = "beats" if lo > 0.5 else ("loses to" if hi < 0.5 else "ties")
    if len(learned["seeds"]) < MIN_SEEDS_FOR_VERDICT:
        word = f"has no verdict yet ({len(learned['seeds'])} seed{'s' * (len(learned['seeds']) > 1)}) against"
    if learned["normalized_score"] is None or classical["normalized_score"] is None:
        by = learned["score_value"] - classical["score_value"]
        return f"{learned['agent']} {word} {classical['agent_spec']} ({by:+.3f} of the score; no bound)"
    by = learned["normalized_score"] - classical["normalized_score"]
    return f"{learned['agent']} {word} {classical['agent_spec']} ({by:+.3f} of the ceiling)"

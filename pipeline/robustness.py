"""Robustness curves: each ladder tier's references, and the runs trained on it or on its base tier (played
zero-shot), evaluated over severities; per curve point the IQM over runs with its stratified bootstrap
interval (a recorded run counts where its record holds every point)."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from envs.hunt import HuntConfig
from envs.hunt.scenarios import LADDER, SCENARIOS

from . import run_records as rr
from .agent_specs import BEST_CLASSICAL, parse_agents
from .eval_cache import evaluate_cached
from .scoring import iqm_ci, tier_score


def _curve(agent: str, trained: str, tier: str, severities: list[float], scores: list[np.ndarray],
           normalized: bool, reps: int, seed: int) -> dict[str, Any]:
    """One robustness curve: the IQM (over runs; one run for a reference) of the score at each severity."""
    points = [iqm_ci(x, reps, seed) if x.size > 1 else [float(x[0])] * 3 for x in scores]
    return {"tier": tier, "agent": agent, "trained": trained, "severities": severities,
            "measure": "normalized score" if normalized else "score", "iqm": [p[0] for p in points],
            "ci95": [p[1:] for p in points], "per_run": [[round(float(v), 4) for v in x] for x in scores]}


def robustness(runs: list[dict[str, Any]], severities: list[float], episodes: int, seed: int,
               reps: int = 5000, max_runs: int | None = None, cache_dir: Path | None = None) -> list[dict[str, Any]]:
    """Robustness curves per ladder tier (safe-control-gym's protocol: train at nominal, evaluate over the
    severity sweep): the oracle and the best classical hunter, the runs trained on the tier (at their
    severity, 1 by default) and the runs trained on its base tier (severity 0's world: zero-shot), each
    evaluated at every severity on the same ``episodes``. The score is normalized by the bound where the
    tier has one (not with evasion). ``max_runs``: each configuration's first runs by seed only (the curves
    cost one evaluation per run, severity and tier)."""
    by: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in runs:
        by[(r["env"], r["configuration"])].append(r)
    curves = []
    for tier in LADDER:
        env_id, base = SCENARIOS[tier]["id"], SCENARIOS[tier]["base"]
        base_id = SCENARIOS[base]["id"]
        sources = [(c, _trained_on(tier, rs[0]), rs) for (e, c), rs in by.items() if e == env_id]
        sources += [(c, f"{base} (zero-shot)", rs) for (e, c), rs in by.items() if e == base_id]
        if not sources:
            continue

        normalized = not HuntConfig.from_kwargs(tier).world.evasive
        for name in ("oracle", "classical"):
            (spec,) = parse_agents(BEST_CLASSICAL[tier] if name == "classical" else name)
            per_s = [np.array([_severity_score(spec, env_id, s, episodes, seed, normalized, cache_dir)])
                     for s in severities]
            curves.append(_curve(name, "-", tier, severities, per_s, normalized, reps, seed))
        for label, trained, rs in sources:
            # a recorded run (its model gone) plays no new point: it counts where its record has them all
            able = [r for r in sorted(rs, key=lambda r: r["seed"]) if has_model(r)
                    or all(rr.robustness_point(r, env_id, s, episodes, seed) is not None for s in severities)]
            chosen = able[:max_runs]
            if not chosen:
                continue
            per_s = [np.array([_run_severity_score(r, env_id, s, episodes, seed, normalized, cache_dir)
                               for r in chosen])
                     for s in severities]
            curve = _curve(label, trained, tier, severities, per_s, normalized, reps, seed)
            curve["seeds"] = [r["seed"] for r in chosen]
            curves.append(curve)
    return curves


def has_model(run: dict[str, Any]) -> bool:
    """Whether a run's model is here to play: a recorded run's never is (a file at the path its trial dir had
    is some other run's, or an unfinished one's)."""
    return run.get("source", "trial") != "record" and Path(run["model"]).is_file()


def _run_severity_score(run: dict[str, Any], env_id: str, severity: float, episodes: int, seed: int,
                        normalized: bool, cache_dir: Path | None) -> float:
    """A run's robustness point: played where its model is here (and noted on the run for its record), else
    its record's."""
    point = rr.robustness_point(run, env_id, severity, episodes, seed)
    if not has_model(run):
        return point["score"]
    (spec,) = parse_agents(f"{run['algo']}={run['model']}")
    score = _severity_score(spec, env_id, severity, episodes, seed, normalized, cache_dir)
    rr.add_robustness_point(run, env_id, severity, episodes, seed, score)
    return score


def _trained_on(tier: str, run: dict[str, Any]) -> str:
    levels = run.get("severity_levels")
    if levels:
        return f"{tier}, severity drawn from {', '.join(f'{x:g}' for x in levels)}"
    return f"{tier} at severity {run['severity']:g}"


def _severity_score(spec: Any, env_id: str, severity: float, episodes: int, seed: int, normalized: bool,
                    cache_dir: Path | None = None) -> float:
    """An agent's score on ``env_id`` at ``severity``: normalized by the bound, or (``normalized`` False: the
    tier has no bound at its harsher severities) the score itself at every severity, one measure a curve."""
    row = evaluate_cached(spec, env_id, episodes, seed, {**spec.env_kwargs, "severity": severity}, cache_dir)
    score, norm = tier_score(row, env_id)
    return norm if normalized else score

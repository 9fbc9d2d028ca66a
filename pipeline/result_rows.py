"""The benchmark's result rows, each kind's fields declared once: a reference's (the oracle, the tier's best
classical hunter, random), a finished run's (one trial's model on the held-out episodes) and a learned
configuration's (its runs pooled over training seeds). `FROM_EVALUATION` is the one place where an
evaluation row's figures (`pipeline.evaluation.evaluate_agent`) take the results' names."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.policy import model_config
from envs.hunt.scenarios import TIER_OF

from . import run_records as rr
from .agent_specs import BEST_CLASSICAL, parse_agents
from .eval_cache import evaluate_cached
from .report import learning_curve
from .scoring import (
    has_values,
    iqm_ci,
    probability_of_improvement,
    score_cis,
    tier_score,
    tier_severity,
    world_kwargs,
)
from .stats import iqm
from .sweep import read_events


def wall_clock_s(run_dir: Path) -> float:
    """Seconds a trial's model trained, summed over its attempts (each start to its end line in
    attempts.jsonl) since its last start from scratch: an attempt that left no checkpoint (a sweep stopped
    before the first) gave the model nothing."""
    total, start = 0.0, None
    for e in read_events(run_dir):
        if e.get("event") == "start":
            if e.get("resumed_from") is None:
                total = 0.0
            start = e.get("time")
        elif start is not None and e.get("time") is not None:
            total += float(e["time"]) - float(start)
            start = None
    return total


# The figures a result row takes from an evaluation row (`pipeline.evaluation.evaluate_agent`), by result-row
# key: the one place where an evaluation's names become the results' (its mean_energy is mean_energy_j here)
FROM_EVALUATION = {
    "capture_rate": "capture_rate", "capture_rate_ci95": "capture_rate_ci95",
    "normalized_capture_rate": "normalized_capture_rate",
    "normalized_capture_rate_ci95": "normalized_capture_rate_ci95",
    "value_rate": "value_rate", "normalized_value_rate": "normalized_value_rate",
    "reachability_bound": "reachability_bound", "mean_time_to_first_capture_s": "mean_time_to_first_capture_s",
    "mean_energy_j": "mean_energy", "mean_debris_taken": "mean_debris_taken",
}
# each kind of row's fields, in the order results/benchmark.json holds them
REFERENCE_FIELDS = (
    "agent", "agent_spec", "kind", "env", "world_kwargs", "severity", "seeds", "episodes", "eval_seed", "score",
    "score_ci95", "normalized_score_ci95", "capture_rate", "capture_rate_ci95", "normalized_capture_rate",
    "normalized_capture_rate_ci95", "value_rate", "normalized_value_rate", "score_value", "normalized_score",
    "reachability_bound", "mean_time_to_first_capture_s", "mean_energy_j", "mean_debris_taken", "env_steps",
    "wall_clock_s")
RUN_FIELDS = (
    "sweep", "trial", "configuration", "algo", "model", "world_kwargs", "severity_levels", "env", "seed",
    "severity", "env_kwargs", "episodes", "eval_seed", "score_value", "normalized_score", "score_ci95",
    "capture_rate", "normalized_capture_rate", "value_rate", "normalized_value_rate",
    "mean_time_to_first_capture_s", "mean_energy_j", "mean_debris_taken", "env_steps", "wall_clock_s", "source",
    "learning_curve", "config")
LEARNED_FIELDS = (  # then, where they apply, per_seed_normalized_score and versus
    "agent", "algo", "kind", "env", "severity", "env_kwargs", "world_kwargs", "sweep", "configuration", "seeds",
    "episodes", "eval_seed", "score", "per_seed_score", "capture_rate", "capture_rate_ci95",
    "per_seed_capture_rate", "score_value", "score_ci95", "normalized_score", "normalized_score_ci95",
    "normalized_capture_rate", "normalized_capture_rate_ci95", "probability_of_improvement",
    "probability_of_improvement_ci95", "mean_time_to_first_capture_s", "mean_energy_j", "mean_debris_taken",
    "env_steps", "wall_clock_s")


def _ordered(fields: tuple[str, ...], values: dict[str, Any]) -> dict[str, Any]:
    """The row of ``fields`` from ``values`` (which may hold more), in that order."""
    return {k: values[k] for k in fields}


def evaluation_figures(row: dict[str, Any]) -> dict[str, Any]:
    """An evaluation row's figures under the results' names (`FROM_EVALUATION`)."""
    return {k: row[v] for k, v in FROM_EVALUATION.items()}


def reference_row(name: str, env_id: str, episodes: int, seed: int, world: dict[str, Any],
                  cache_dir: Path | None = None) -> dict[str, Any]:
    """A reference's row ("oracle", "classical": the tier's best classical hunter, "random") on the episodes."""
    agent = BEST_CLASSICAL[TIER_OF[env_id]] if name == "classical" else name
    (spec,) = parse_agents(agent)
    row = evaluate_cached(spec, env_id, episodes, seed, world, cache_dir)
    score, norm = tier_score(row, env_id, world)
    score_ci, norm_ci = score_cis(row, env_id, world)
    return _ordered(REFERENCE_FIELDS, {
        **evaluation_figures(row), "agent": name, "agent_spec": agent, "kind": "reference", "env": env_id,
        "world_kwargs": world, "severity": tier_severity(env_id, world), "seeds": None, "episodes": episodes,
        "eval_seed": seed, "score": "value_rate" if has_values(env_id, world) else "capture_rate",
        "score_ci95": score_ci, "normalized_score_ci95": None if norm is None else norm_ci, "score_value": score,
        "normalized_score": norm, "env_steps": None, "wall_clock_s": None})


def trial_run(t: dict[str, Any], sweep: str, run_dir: Path, episodes: int, seed: int,
              cache_dir: Path | None) -> dict[str, Any]:
    """A finished trial's run row from its dir: its model evaluated on the held-out episodes, its learning
    curve and settings read for its record (`pipeline.run_records`)."""
    import yaml

    (spec,) = parse_agents(f"{t['algo']}={run_dir / 'model.zip'}")
    row = evaluate_cached(spec, t["env"], episodes, seed, None, cache_dir)
    world = world_kwargs(spec.env_kwargs)
    score, norm = tier_score(row, t["env"], world)
    trained = (model_config(run_dir / "model.zip").get("env_kwargs") or {}).get("severity_levels")
    curve = learning_curve(run_dir / "model.zip")
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text()) if (run_dir / "config.yaml").is_file() else None
    return _ordered(RUN_FIELDS, {
        **evaluation_figures(row), "sweep": sweep, "trial": t["trial"], "configuration": t["configuration"],
        "algo": t["algo"], "model": str(run_dir / "model.zip"), "world_kwargs": world, "severity_levels": trained,
        "env": t["env"], "seed": t["seed"], "severity": tier_severity(t["env"], spec.env_kwargs),
        "env_kwargs": spec.env_kwargs, "episodes": episodes, "eval_seed": seed, "score_value": score,
        "normalized_score": norm, "score_ci95": score_cis(row, t["env"], world)[0],
        "env_steps": int(t["timesteps"]), "wall_clock_s": round(wall_clock_s(run_dir), 1), "source": "trial",
        "learning_curve": None if curve is None else rr.thin_curve(*curve),
        "config": None if cfg is None else rr.portable_config(cfg)})


def learned_row(label: str, runs: list[dict[str, Any]], classical: dict[str, Any] | None, reps: int,
                seed: int) -> dict[str, Any]:
    """A learned configuration's row on a tier: its runs pooled over training seeds (IQMs with stratified
    bootstrap intervals over seeds), and its probability of improvement over the ``classical`` row."""
    r0 = runs[0]
    score = np.array([r["score_value"] for r in runs])
    capture = np.array([r["capture_rate"] for r in runs])
    norm = [r["normalized_score"] for r in runs]
    ncap = [r["normalized_capture_rate"] for r in runs]
    valued = has_values(r0["env"], r0["world_kwargs"])
    row = _ordered(LEARNED_FIELDS, {
        "agent": label, "algo": r0["algo"], "kind": "learned", "env": r0["env"], "severity": r0["severity"],
        "env_kwargs": r0["env_kwargs"], "world_kwargs": r0["world_kwargs"], "sweep": r0["sweep"],
        "configuration": r0["configuration"], "seeds": [r["seed"] for r in runs], "episodes": r0["episodes"],
        "eval_seed": r0["eval_seed"], "score": "value_rate" if valued else "capture_rate",
        "per_seed_score": [round(float(s), 4) for s in score],
        "capture_rate": float(iqm([capture])), "capture_rate_ci95": iqm_ci(capture, reps, seed)[1:],
        "per_seed_capture_rate": [round(float(s), 4) for s in capture],
        "score_value": float(iqm([score])), "score_ci95": iqm_ci(score, reps, seed)[1:],
        "normalized_score": None, "normalized_score_ci95": None,
        "normalized_capture_rate": None, "normalized_capture_rate_ci95": None,
        "probability_of_improvement": None, "probability_of_improvement_ci95": None,
        "mean_time_to_first_capture_s": _mean([r["mean_time_to_first_capture_s"] for r in runs]),
        "mean_energy_j": float(np.mean([r["mean_energy_j"] for r in runs])),
        "mean_debris_taken": float(np.mean([r["mean_debris_taken"] for r in runs])),
        "env_steps": int(np.mean([r["env_steps"] for r in runs])),
        "wall_clock_s": round(float(np.mean([r["wall_clock_s"] for r in runs])), 1)})
    if all(n is not None for n in norm):
        n = np.array(norm, dtype=float)
        ci = iqm_ci(n, reps, seed)
        row.update(normalized_score=ci[0], normalized_score_ci95=ci[1:],
                   per_seed_normalized_score=[round(float(s), 4) for s in n])
        ci = iqm_ci(np.array(ncap, dtype=float), reps, seed)
        row.update(normalized_capture_rate=ci[0], normalized_capture_rate_ci95=ci[1:])
    if classical is not None:
        p = probability_of_improvement(score, classical["score_value"], reps, seed)
        row.update(probability_of_improvement=p[0], probability_of_improvement_ci95=p[1:],
                   versus=classical["agent_spec"])
    return row


def _mean(values: list[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None

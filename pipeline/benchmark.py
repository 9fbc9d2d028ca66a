"""The benchmark's results: each tier's learned runs against its ceilings and its best classical hunter.

`build_results(sweep_dirs)` evaluates, on every tier a sweep trained on, the same held-out episodes (the
sweep file's evaluation: 200 episodes from seed 10000 for configs/sweeps/benchmark-*.yaml) for

* the references: the reachability bound (`envs.world.ceiling`), the privileged `OracleAgent`, the tier's
  best classical hunter (`pipeline.evaluation.BEST_CLASSICAL`, chosen on training seeds) and random;
* every finished trial's final model (one row per configuration and tier, pooling its training seeds).

A tier's **score** is the capture rate, or the value rate where its insects' values differ (the forage tier);
"normalized" divides by the reachability bound of the same episodes. A learned row gives per-seed scores,
their IQM with a 95 % stratified bootstrap interval over seeds (rliable; one task), and the probability of
improvement over the best classical hunter: the share of runs whose score beats the classical hunter's on the
same episodes (ties count half: rliable's P(X > Y) against the one score of a deterministic agent), with a
bootstrap interval over runs. The verdict per tier: learning **beats** the classical hunter where that
interval lies above 0.5, **loses** where it lies below, **ties** otherwise; "by" is the difference of the
IQM normalized score and the classical hunter's normalized score, in fractions of the ceiling.

`write_results(results, out)` writes ``benchmark.json``, ``benchmark.md`` and ``benchmark_profile.png`` (a
performance profile over all tiers: the share of runs, each tier weighted equally, whose normalized score
exceeds tau). `python evaluate.py --benchmark runs/sweeps/benchmark-ppo [more sweep dirs] --out results`.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from agents.errors import ConfigError
from agents.policy import model_config
from envs.hunt import HuntConfig
from envs.hunt.scenarios import DEFAULT_SEVERITY, LADDER, SCENARIOS, TIER_OF

from . import run_records as rr
from .atomic import atomic_path, file_set
from .eval_cache import code_identity, evaluate_cached
from .evaluation import BEST_CLASSICAL, evaluate_agent, learning_curve, parse_agents
from .stats import iqm, stratified_bootstrap_ci
from .sweep import RESULTS, read_events
from .sweep_report import load_results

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


def _score(row: dict[str, Any], env_id: str, world: dict[str, Any] | None = None) -> tuple[float, float | None]:
    """(score, normalized score) of an evaluation row: value figures on a valued tier, capture figures else."""
    if has_values(env_id, world):
        return row["value_rate"], row["normalized_value_rate"]
    return row["capture_rate"], row["normalized_capture_rate"]


def _score_cis(row: dict[str, Any], env_id: str, world: dict[str, Any] | None) -> tuple[list, list]:
    """The 95 % intervals (over episodes) of `_score`'s two figures."""
    if has_values(env_id, world):
        return row["value_rate_ci95"], row["normalized_value_rate_ci95"]
    return row["capture_rate_ci95"], row["normalized_capture_rate_ci95"]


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


def probability_of_improvement(scores: np.ndarray, reference: float, reps: int = 5000,
                               seed: int = 0) -> list[float]:
    """[P, low, high]: the share of runs scoring above ``reference`` (ties count half), with a 95 % percentile
    bootstrap over runs."""
    scores = np.asarray(scores, dtype=float)

    def share(tasks):
        x = np.asarray(tasks[0])
        return ((x > reference) + 0.5 * (x == reference)).mean(axis=-1)

    return list(stratified_bootstrap_ci([scores], share, reps, seed))


def _reference_row(name: str, env_id: str, episodes: int, seed: int, world: dict[str, Any],
                   cache_dir: Path | None = None) -> dict[str, Any]:
    agent = BEST_CLASSICAL[TIER_OF[env_id]] if name == "classical" else name
    (spec,) = parse_agents(agent)
    row = evaluate_cached(spec, env_id, episodes, seed, world, cache_dir)
    score, norm = _score(row, env_id, world)
    score_ci, norm_ci = _score_cis(row, env_id, world)
    return {"agent": name, "agent_spec": agent, "kind": "reference", "env": env_id, "world_kwargs": world,
            "severity": tier_severity(env_id, world), "seeds": None, "episodes": episodes, "eval_seed": seed,
            "score": "value_rate" if has_values(env_id, world) else "capture_rate",
            "score_ci95": score_ci, "normalized_score_ci95": None if norm is None else norm_ci,
            "capture_rate": row["capture_rate"], "capture_rate_ci95": row["capture_rate_ci95"],
            "normalized_capture_rate": row["normalized_capture_rate"],
            "normalized_capture_rate_ci95": row["normalized_capture_rate_ci95"],
            "value_rate": row["value_rate"], "normalized_value_rate": row["normalized_value_rate"],
            "score_value": score, "normalized_score": norm, "reachability_bound": row["reachability_bound"],
            "mean_time_to_first_capture_s": row["mean_time_to_first_capture_s"], "mean_energy_j": row["mean_energy"],
            "mean_debris_taken": row["mean_debris_taken"], "env_steps": None, "wall_clock_s": None}


def _trial_run(t: dict[str, Any], sweep: str, run_dir: Path, episodes: int, seed: int,
               cache_dir: Path | None) -> dict[str, Any]:
    """A finished trial's run row from its dir: its model evaluated on the held-out episodes, its learning
    curve and settings read for its record (`pipeline.run_records`)."""
    import yaml

    (spec,) = parse_agents(f"{t['algo']}={run_dir / 'model.zip'}")
    row = evaluate_cached(spec, t["env"], episodes, seed, None, cache_dir)
    world = world_kwargs(spec.env_kwargs)
    score, norm = _score(row, t["env"], world)
    trained = (model_config(run_dir / "model.zip").get("env_kwargs") or {}).get("severity_levels")
    curve = learning_curve(run_dir / "model.zip")
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text()) if (run_dir / "config.yaml").is_file() else None
    return {"sweep": sweep, "trial": t["trial"], "configuration": t["configuration"], "algo": t["algo"],
            "model": str(run_dir / "model.zip"), "world_kwargs": world, "severity_levels": trained,
            "env": t["env"], "seed": t["seed"], "severity": tier_severity(t["env"], spec.env_kwargs),
            "env_kwargs": spec.env_kwargs, "episodes": episodes, "eval_seed": seed, "score_value": score,
            "normalized_score": norm, "score_ci95": _score_cis(row, t["env"], world)[0],
            "capture_rate": row["capture_rate"],
            "normalized_capture_rate": row["normalized_capture_rate"], "value_rate": row["value_rate"],
            "normalized_value_rate": row["normalized_value_rate"],
            "mean_time_to_first_capture_s": row["mean_time_to_first_capture_s"],
            "mean_energy_j": row["mean_energy"], "mean_debris_taken": row["mean_debris_taken"],
            "env_steps": int(t["timesteps"]), "wall_clock_s": round(wall_clock_s(run_dir), 1),
            "source": "trial", "learning_curve": None if curve is None else rr.thin_curve(*curve),
            "config": None if cfg is None else rr.portable_config(cfg)}


def _recorded_run(rec: dict[str, Any], records_dir: Path, episodes: int | None, seed: int | None) -> dict[str, Any]:
    run = rr.run_from_record(rec)
    path = rr.record_path(records_dir, run["sweep"], rec["trial"])
    if (episodes is not None and run["episodes"] != episodes) or (seed is not None and run["eval_seed"] != seed):
        raise ConfigError(f"run record {path} was evaluated on {run['episodes']} episodes from seed "
                          f"{run['eval_seed']}, and its model is not here to play others: give --episodes "
                          f"{run['episodes']} --seed {run['eval_seed']}, or another --out")
    return run


def _run_rows(sweep_dir: Path, episodes: int | None, seed: int | None, cache_dir: Path | None = None,
              records_dir: Path | None = None) -> list[dict[str, Any]]:
    """Each finished trial of a sweep: from its trial dir where that is there and done (evaluated on the
    held-out episodes), else from its run record in ``records_dir`` (a run trained on another machine or in
    an earlier session). A sweep dir that is not there at all is fine where records of its name are."""
    from .sweep import trial_status

    sweep_dir = Path(sweep_dir)
    summary = load_results(sweep_dir) if (sweep_dir / RESULTS).is_file() else None
    name = summary["sweep"] if summary else sweep_dir.name
    records = rr.read_records(records_dir, name)
    if summary is None and not records:
        raise ConfigError(f"--benchmark: not a sweep dir (no {RESULTS}), and no run records of sweep {name!r} "
                          f"in {records_dir}: {sweep_dir}")
    if summary is not None:
        episodes = episodes or summary["evaluation"]["episodes"]
        seed = summary["evaluation"]["seed"] if seed is None else seed
    runs = []
    for t in summary["trials"] if summary else []:
        run_dir = sweep_dir / t["run_dir"]
        t = {**t, **trial_status(run_dir)}  # the run dir is the truth (finished since, or deleted since)
        if t["status"] == "done":
            runs.append(_trial_run(t, name, run_dir, episodes, seed, cache_dir))
        elif t["trial"] in records:
            runs.append(_recorded_run(records[t["trial"]], records_dir, episodes, seed))
    if summary is not None:  # the sweep's trials are the summary's: a record of none of them is not its run
        stray = sorted(set(records) - {t["trial"] for t in summary["trials"]})
        if stray:
            raise ConfigError(f"run records {', '.join(stray[:3])}{' ...' if len(stray) > 3 else ''} in "
                              f"{records_dir / name} are of no trial of sweep {name!r} now; remove them (git rm), "
                              "or restore the sweep file's grid")
        return runs
    # no sweep dir: the records alone, seed-major and the tiers in registration order (with a sweep dir, its
    # summary gives the grid's own order)
    order = list(TIER_OF)
    for rec in sorted(records.values(), key=lambda r: (r["run"]["seed"], order.index(r["run"]["env"])
                                                       if r["run"]["env"] in order else 0, r["trial"])):
        runs.append(_recorded_run(rec, records_dir, episodes, seed))
        episodes, seed = runs[-1]["episodes"], runs[-1]["eval_seed"]
    return runs


def _ci(x: np.ndarray, reps: int, seed: int) -> list[float]:
    return list(stratified_bootstrap_ci([x], iqm, reps, seed))


def _learned_row(label: str, runs: list[dict[str, Any]], classical: dict[str, Any] | None, reps: int,
                 seed: int) -> dict[str, Any]:
    r0 = runs[0]
    score = np.array([r["score_value"] for r in runs])
    capture = np.array([r["capture_rate"] for r in runs])
    norm = [r["normalized_score"] for r in runs]
    ncap = [r["normalized_capture_rate"] for r in runs]
    valued = has_values(r0["env"], r0["world_kwargs"])
    row = {"agent": label, "algo": r0["algo"], "kind": "learned", "env": r0["env"], "severity": r0["severity"],
           "env_kwargs": r0["env_kwargs"], "world_kwargs": r0["world_kwargs"], "sweep": r0["sweep"],
           "configuration": r0["configuration"], "seeds": [r["seed"] for r in runs], "episodes": r0["episodes"],
           "eval_seed": r0["eval_seed"], "score": "value_rate" if valued else "capture_rate",
           "per_seed_score": [round(float(s), 4) for s in score],
           "capture_rate": float(iqm([capture])), "capture_rate_ci95": _ci(capture, reps, seed)[1:],
           "per_seed_capture_rate": [round(float(s), 4) for s in capture],
           "score_value": float(iqm([score])), "score_ci95": _ci(score, reps, seed)[1:],
           "normalized_score": None, "normalized_score_ci95": None,
           "normalized_capture_rate": None, "normalized_capture_rate_ci95": None,
           "probability_of_improvement": None, "probability_of_improvement_ci95": None,
           "mean_time_to_first_capture_s": _mean([r["mean_time_to_first_capture_s"] for r in runs]),
           "mean_energy_j": float(np.mean([r["mean_energy_j"] for r in runs])),
           "mean_debris_taken": float(np.mean([r["mean_debris_taken"] for r in runs])),
           "env_steps": int(np.mean([r["env_steps"] for r in runs])),
           "wall_clock_s": round(float(np.mean([r["wall_clock_s"] for r in runs])), 1)}
    if all(n is not None for n in norm):
        n = np.array(norm, dtype=float)
        ci = _ci(n, reps, seed)
        row.update(normalized_score=ci[0], normalized_score_ci95=ci[1:],
                   per_seed_normalized_score=[round(float(s), 4) for s in n])
        ci = _ci(np.array(ncap, dtype=float), reps, seed)
        row.update(normalized_capture_rate=ci[0], normalized_capture_rate_ci95=ci[1:])
    if classical is not None:
        p = probability_of_improvement(score, classical["score_value"], reps, seed)
        row.update(probability_of_improvement=p[0], probability_of_improvement_ci95=p[1:],
                   versus=classical["agent_spec"])
    return row


def _mean(values: list[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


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


def _curve(agent: str, trained: str, tier: str, severities: list[float], scores: list[np.ndarray],
           normalized: bool, reps: int, seed: int) -> dict[str, Any]:
    """One robustness curve: the IQM (over runs; one run for a reference) of the score at each severity."""
    points = [_ci(x, reps, seed) if x.size > 1 else [float(x[0])] * 3 for x in scores]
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
    score, norm = _score(row, env_id)
    return norm if normalized else score


def curve_legend(curve: dict[str, Any]) -> str:
    """A robustness curve's legend entry, the same on every tier's panel (one colour for one regime
    everywhere): the reference's name, or the agent and how it was trained relative to the panel's tier."""
    if curve["agent"] in REFERENCES:
        return "classical (the tier's best)" if curve["agent"] == "classical" else curve["agent"]
    trained = curve["trained"]
    if trained.endswith("(zero-shot)"):
        return f"{curve['agent']}, trained on the base tier (zero-shot)"
    return f"{curve['agent']}, trained on the tier{trained.removeprefix(curve['tier'])}"


def plot_robustness(curves: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tiers = list(dict.fromkeys(c["tier"] for c in curves))
    legends = list(dict.fromkeys(curve_legend(c) for c in curves))
    palette = plt.get_cmap("tab10").colors
    colour = {name: palette[i % len(palette)] for i, name in enumerate(legends)}
    cols = min(3, len(tiers))
    rows = -(-len(tiers) // cols)
    if rows * cols == len(tiers):  # empty panels hold the legend; without any, a row of them under the grid
        rows += 1
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    handles = {}
    for ax, tier in zip(axes.flat, tiers, strict=False):
        for c in (c for c in curves if c["tier"] == tier):
            name = curve_legend(c)
            ref = c["agent"] in REFERENCES
            (line,) = ax.plot(c["severities"], c["iqm"], "s--" if ref else "o-", color=colour[name], lw=1.5)
            handles.setdefault(name, line)
            if not ref:
                ax.fill_between(c["severities"], [ci[0] for ci in c["ci95"]], [ci[1] for ci in c["ci95"]],
                                color=colour[name], alpha=0.15)
        base = SCENARIOS.get(tier, {}).get("base")  # a ladder tier's zero-shot curves come from its base
        ax.set_title(f"{tier} (base: {base})" if base else tier)
        ax.set_xlabel("severity")
        ax.set_ylabel(next(c["measure"] for c in curves if c["tier"] == tier))
        ax.set_ylim(-0.02, 1.05)
        ax.grid(alpha=0.3)
    rest = list(axes.flat)[len(tiers):]
    for ax in rest:
        ax.axis("off")
    fig.tight_layout()
    box = rest[0].get_position()
    right = rest[-1].get_position()
    fig.legend([handles[n] for n in legends], legends, fontsize=8, frameon=False, loc="center",
               bbox_to_anchor=((box.x0 + right.x1) / 2, (box.y0 + box.y1) / 2))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)


def build_results(sweep_dirs: list[Path], episodes: int | None = None, seed: int | None = None,
                  reps: int = 5000, severities: list[float] | None = None,
                  robustness_episodes: int = 100, robustness_runs: int | None = None,
                  cache_dir: Path | None = None, records_dir: Path | None = None) -> dict[str, Any]:
    """The benchmark's results from these sweep dirs (module doc); ``cache_dir``: reuse and store each
    evaluation's row there (`pipeline.eval_cache`; None evaluates everything); ``records_dir``: the run
    records (`pipeline.run_records`) that stand for trials whose dirs are not here (None: trial dirs only)."""
    if not sweep_dirs:
        raise ConfigError("--benchmark needs at least one sweep dir")
    runs: list[dict[str, Any]] = []
    for d in sweep_dirs:
        runs += _run_rows(Path(d), episodes, seed, cache_dir, records_dir)
    if not runs:
        raise ConfigError(f"no finished trials in {', '.join(str(d) for d in sweep_dirs)}")
    evaluations = {(r["episodes"], r["eval_seed"]) for r in runs}
    if len(evaluations) > 1:  # one table compares the same episodes
        raise ConfigError(f"the sweeps' runs were evaluated on different episodes ({sorted(evaluations)} as "
                          "(episodes, first seed)); give --episodes and --seed, or regenerate them apart")
    # one row per (env, world, sweep, configuration); references per (env, world): the same episodes
    groups: dict[tuple[str, str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in runs:
        groups[(r["env"], json.dumps(r["world_kwargs"], sort_keys=True), r["sweep"], r["configuration"])].append(r)
    names = defaultdict(set)
    for env_id, world, sweep, cname in groups:
        names[(env_id, world, cname)].add(sweep)
    rows, verdicts, labelled = [], [], []
    for env_id, world in dict.fromkeys((e, w) for e, w, _, _ in groups):
        first = next(r for r in runs if r["env"] == env_id)
        kw = json.loads(world)
        refs = {name: _reference_row(name, env_id, first["episodes"], first["eval_seed"], kw, cache_dir)
                for name in REFERENCES}
        rows += refs.values()
        for (e, w, sweep, cname), group in groups.items():
            if (e, w) != (env_id, world):
                continue
            label = cname if len(names[(e, w, cname)]) == 1 else f"{sweep}/{cname}"
            row = _learned_row(label, sorted(group, key=lambda r: r["seed"]), refs["classical"], reps,
                               first["eval_seed"])
            rows.append(row)
            labelled.append((label, group))
            verdicts.append({"env": env_id, "severity": row["severity"], "world_kwargs": kw, "agent": label,
                             "verdict": verdict(row, refs["classical"])})
    curves = (robustness(runs, severities, robustness_episodes, runs[0]["eval_seed"], reps, robustness_runs,
                         cache_dir) if severities else [])
    recovered = rr.recovered_curves(records_dir)
    learning = [c for c in (rr.fuller_curve(learning_curves(label, group, reps),
                                            rr.recovered_curve(recovered, label, group[0]["env"]))
                            for label, group in labelled) if c is not None]
    code = code_identity()
    recorded = [r for r in runs if r["source"] == "record"]
    return {"episodes": runs[0]["episodes"], "eval_seed": runs[0]["eval_seed"], "bootstrap_reps": reps,
            "learning_curves": learning,
            "sweeps": [str(d) for d in sweep_dirs], "rows": rows, "verdicts": verdicts, "runs": runs,
            "robustness": curves, "robustness_episodes": robustness_episodes if curves else None,
            "robustness_runs": robustness_runs if curves else None,
            "total_env_steps": int(sum(r["env_steps"] for r in runs)),
            "total_wall_clock_s": round(sum(r["wall_clock_s"] for r in runs), 1),
            "records": {"dir": None if records_dir is None else rr.portable_path(records_dir),
                        "recorded_runs": len(recorded),
                        "evaluated_under_other_code": sum(not rr.same_code(r["recorded_code"], code)
                                                          for r in recorded)},
            "code": code}


def write_run_records(results: dict[str, Any], records_dir: Path) -> list[Path]:
    """A record (`pipeline.run_records`) of every run evaluated from its trial dir this time, written or
    rewritten (keeping the robustness points, and the learning curve, that its earlier record of the same run
    and code holds and this evaluation did not redo); a recorded run's record is left as it stands."""
    written, earlier = [], {}
    for r in results["runs"]:
        if r["source"] == "trial":
            if r["sweep"] not in earlier:  # each sweep's folder read once
                earlier[r["sweep"]] = rr.read_records(records_dir, r["sweep"])
            old = earlier[r["sweep"]].get(r["trial"])
            new = rr.make_record(r, results["code"], r["trial"], "trial")
            written.append(rr.write_record(records_dir, rr.merged(new, old)))
    return written


CURVE_POINTS = 40  # env-step grid of a learning curve


def learning_curves(label: str, runs: list[dict[str, Any]], reps: int = 5000) -> dict[str, Any] | None:
    """A configuration's learning curve on one tier: each run's training capture rate (TensorBoard's
    charts/capture_rate: the training envs' finished episodes, stochastic policy; a recorded run's from its
    record, and none for a run recovered without one) interpolated onto a common
    env-step grid (from the latest first logged step to the earliest last one: no run is extrapolated), the
    IQM over runs with a 95 % stratified bootstrap interval at each point; the wall-clock axis maps the steps
    at the runs' mean training speed (wall-clock over env steps, averaged over the runs)."""
    curves = [(r, rr.curve_arrays(r.get("learning_curve"))) for r in runs]
    curves = [(r, c) for r, c in curves if c is not None and len(c[0]) > 1]
    if not curves:
        return None
    top = min(float(c[0][-1]) for _, c in curves)
    grid = np.linspace(max(float(c[0][0]) for _, c in curves), top, CURVE_POINTS)
    values = np.array([np.interp(grid, c[0], c[1]) for _, c in curves])  # (runs, points)
    points = [_ci(values[:, j], reps, j) if len(curves) > 1 else [float(values[0, j])] * 3
              for j in range(len(grid))]
    rate = np.mean([r["wall_clock_s"] / max(r["env_steps"], 1) for r, _ in curves])  # s per env step
    return {"env": runs[0]["env"], "agent": label, "runs": len(curves), "env_steps": grid.round().tolist(),
            "wall_clock_h": (grid * rate / 3600).round(4).tolist(), "iqm": [p[0] for p in points],
            "ci95": [p[1:] for p in points], "metric": "training capture rate (charts/capture_rate)"}


def plot_learning(curves: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), squeeze=False)
    for c in curves:
        label = f"{c['agent']} / {TIER_OF[c['env']]} ({c['runs']} runs)"
        lo, hi = [x[0] for x in c["ci95"]], [x[1] for x in c["ci95"]]
        for ax, x in zip(axes[0], (np.asarray(c["env_steps"]) / 1e6, c["wall_clock_h"]), strict=True):
            ax.plot(x, c["iqm"], label=label)
            ax.fill_between(x, lo, hi, alpha=0.2)
    for ax, xlabel in zip(axes[0], ("env steps (millions)", "training wall-clock per run (h, 1 CPU)"), strict=True):
        ax.set_xlabel(xlabel)
        ax.set_ylabel("training capture rate (IQM over runs)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    if curves:
        axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)


def _f(x: float | None) -> str:
    return "-" if x is None else f"{x:.3f}"


def _fci(x: float | None, ci: list[float] | None) -> str:
    return "-" if x is None else (f"{x:.3f}" if not ci else f"{x:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]")


def _robustness_flags(results: dict[str, Any]) -> str:
    """The --robustness flags that made these results' curves ('' without curves)."""
    curves = results.get("robustness") or []
    if not curves:
        return ""
    flags = " --robustness " + ",".join(f"{x:g}" for x in curves[0]["severities"])
    if results.get("robustness_episodes") not in (None, 100):
        flags += f" --robustness-episodes {results['robustness_episodes']}"
    if results.get("robustness_runs"):
        flags += f" --robustness-runs {results['robustness_runs']}"
    return flags


def _records_line(results: dict[str, Any]) -> str:
    rec = results.get("records") or {}
    n = rec.get("recorded_runs") or 0
    if not n:
        return ""
    other = rec.get("evaluated_under_other_code") or 0
    return (f" {n} of the {len(results['runs'])} runs count from their run records in `{rec['dir']}` (trained "
            "on another machine or in an earlier session: their trial dirs, and models, are not here)"
            + (f"; {other} of them were evaluated under other code than these results'" if other else "") + ".")


def markdown(results: dict[str, Any]) -> str:
    lines = ["# Benchmark results", "",
             f"{results['episodes']} held-out episodes per agent and tier (seeds {results['eval_seed']}+, the same "
             "episodes for every agent). Score: the capture rate, or the value rate on the forage tier; "
             "normalized: over the reachability bound of the same episodes. Learned rows: IQM over training "
             f"seeds, 95 % stratified bootstrap intervals ({results['bootstrap_reps']} resamples); P(> classical): "
             "the share of runs beating the tier's best classical hunter (ties half). References: one "
             "deterministic agent, 95 % bootstrap over episodes. Generated by `python evaluate.py --benchmark "
             + " ".join(results["sweeps"]) + _robustness_flags(results) + "`." + _records_line(results), "",
             "| tier | severity | agent | seeds | score | normalized | capture rate | P(> classical) | "
             "1st catch (s) | energy (J) | env steps / run | wall-clock / run (s) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in results["rows"]:
        tier = TIER_OF[r["env"]]
        sev = "-" if r["severity"] is None else f"{r['severity']:g}"
        name = r["agent"] if r["kind"] == "learned" else f"{r['agent']} (`{r['agent_spec']}`)"
        seeds = "-" if r["seeds"] is None else str(len(r["seeds"]))
        score = _fci(r["score_value"], r.get("score_ci95"))
        norm = _fci(r["normalized_score"], r.get("normalized_score_ci95"))
        poi = _fci(r.get("probability_of_improvement"), r.get("probability_of_improvement_ci95"))
        steps = "-" if r["env_steps"] is None else f"{r['env_steps']:,}"
        wall = "-" if r["wall_clock_s"] is None else f"{r['wall_clock_s']:,.0f}"
        lines.append(f"| {tier} | {sev} | {name} | {seeds} | {score} | {norm} | {_f(r['capture_rate'])} | {poi} | "
                     f"{_f(r['mean_time_to_first_capture_s'])} | {_f(r['mean_energy_j'])} | {steps} | {wall} |")
    lines += ["", "## Per tier", ""] + [f"- {TIER_OF[v['env']]}: {v['verdict']}" for v in results["verdicts"]]
    lines += ["", "## Per-seed scores", "", "| tier | agent | seeds | scores | normalized |",
              "| --- | --- | --- | --- | --- |"]
    for r in results["rows"]:
        if r["kind"] == "learned":
            norm = ", ".join(f"{x:.3f}" for x in r.get("per_seed_normalized_score", []))
            lines.append(f"| {TIER_OF[r['env']]} | {r['agent']} | {', '.join(map(str, r['seeds']))} | "
                         f"{', '.join(f'{x:.3f}' for x in r['per_seed_score'])} | {norm or '-'} |")
    if results.get("robustness"):
        lines += ["", "## Robustness curves", "",
                  f"{results['robustness_episodes']} held-out episodes per point; IQM over runs (95 % stratified "
                  "bootstrap) of the normalized score (the score with evasion, which has no bound); "
                  + ("every run" if not results.get("robustness_runs") else
                     f"each configuration's first {results['robustness_runs']} runs by seed") + ".", "",
                  "| tier | agent | trained on | " + " | ".join(f"severity {s:g}" for s in
                                                           results["robustness"][0]["severities"]) + " |",
                  "| --- | --- | --- | " + " | ".join("---" for _ in results["robustness"][0]["severities"]) + " |"]
        for c in results["robustness"]:
            cells = " | ".join(_fci(v, ci if c["agent"] not in REFERENCES else None)
                               for v, ci in zip(c["iqm"], c["ci95"], strict=True))
            lines.append(f"| {c['tier']} | {c['agent']} | {c['trained']} | {cells} |")
        lines += ["", "![robustness curves](robustness.png)"]
    if results.get("learning_curves"):
        lines += ["", "## Learning curves", "", "The training envs' capture rate (stochastic policy, charts/"
                  "capture_rate), IQM over runs with 95 % intervals, against env steps and each run's training "
                  "wall-clock (one CPU per run).", "", "| tier | agent | runs | at 1/4 of the steps | at 1/2 | at the "
                  "end | wall-clock to the end (h) |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for c in results["learning_curves"]:
            n = len(c["iqm"])
            at = [c["iqm"][min(n - 1, round(f * (n - 1)))] for f in (0.25, 0.5, 1.0)]
            runs = f"{c['runs']}" + (" (recovered)" if c.get("recovered") else "")
            lines.append(f"| {TIER_OF[c['env']]} | {c['agent']} | {runs} | {at[0]:.3f} | {at[1]:.3f} | "
                         f"{at[2]:.3f} | {c['wall_clock_h'][-1]:.2f} |")
        sources = sorted({c["recovered"] for c in results["learning_curves"] if c.get("recovered")})
        if sources:
            lines += ["", "Recovered: " + "; ".join(sources) + "."]
        lines += ["", "![learning curves](learning_curves.png)"]
    if results.get("reference_checks"):
        lines += ["", "## Reference models on other held-out episodes", "",
                  "| model | env | seeds | score there | committed score | 95 % agreement interval | reproduced |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for c in results["reference_checks"]:
            lo, hi = c["agreement_interval"]
            lines.append(f"| `{c['model']}` | {c['env']} | {c['seed']}-{c['seed'] + c['episodes'] - 1} | "
                         f"{c['score']:.3f} | {c['committed']:.3f} | [{lo:.3f}, {hi:.3f}] | "
                         f"{'yes' if c['reproduced'] else 'NO'} |")
    lines += ["", f"Compute: {results['total_env_steps']:,} env steps, {results['total_wall_clock_s'] / 3600:.1f} h of "
              "training wall-clock summed over runs.", "", "![performance profile](benchmark_profile.png)"]
    return "\n".join(lines) + "\n"


def performance_profile(results: dict[str, Any], taus: np.ndarray,
                        keep: Any = None) -> dict[str, np.ndarray]:
    """Per agent: the share of runs (each tier weighted equally) whose normalized score exceeds each tau;
    references count as one run per tier. Tiers without a bound are left out; ``keep`` (a row -> bool) picks
    the rows."""
    by_agent: dict[str, list[np.ndarray]] = defaultdict(list)
    for r in results["rows"]:
        if r["normalized_score"] is None or (keep is not None and not keep(r)):
            continue
        scores = np.array(r.get("per_seed_normalized_score", [r["normalized_score"]]), dtype=float)
        by_agent[r["agent"]].append((scores[None, :] > taus[:, None]).mean(axis=1))
    return {a: np.mean(v, axis=0) for a, v in by_agent.items()}


def _where(row: dict[str, Any]) -> tuple[str, str]:
    return row["env"], json.dumps(row.get("world_kwargs") or {}, sort_keys=True)


def plot_profile(results: dict[str, Any], path: Path) -> None:
    """One panel per learned configuration: its profile and the references' over the same tiers (so every
    curve of a panel counts the same tiers)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    taus = np.linspace(0.0, 1.05, 106)
    learned = list(dict.fromkeys(r["agent"] for r in results["rows"] if r["kind"] == "learned")) or [None]
    fig, axes = plt.subplots(1, len(learned), figsize=(6.0 * len(learned), 4.2), squeeze=False)
    for ax, agent in zip(axes.flat, learned, strict=True):
        tiers = {_where(r) for r in results["rows"] if agent is None or r["agent"] == agent}
        shown = performance_profile(results, taus, lambda r, a=agent, t=tiers: _where(r) in t
                                    and (r["kind"] == "reference" or r["agent"] == a))
        for name, share in shown.items():
            ax.plot(taus, share, label=name, lw=2 if name not in REFERENCES else 1.2,
                    ls="-" if name not in REFERENCES else "--")
        ax.set_title(f"{agent or 'references'}: {len(tiers)} tier(s)")
        ax.set_xlabel("normalized score tau (over the reachability bound)")
        ax.set_ylabel("fraction of runs with score > tau")
        ax.set_ylim(-0.02, 1.02)
        if ax.lines:
            ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def row_runs(results: dict[str, Any], row: dict[str, Any]) -> list[dict[str, Any]]:
    """The runs a learned row of ``results`` sums up: its env, configuration, sweep and world."""
    return [r for r in results["runs"] if r["env"] == row["env"] and r["configuration"] == row["configuration"]
            and r["sweep"] == row["sweep"] and r["world_kwargs"] == row["world_kwargs"]]


def median_run(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The run with the median score (the lower of the two middle ones for an even count; ties by seed)."""
    order = sorted(runs, key=lambda r: (r["score_value"], r["seed"]))
    return order[(len(order) - 1) // 2]


REPO_ROOT = Path(__file__).resolve().parents[1]


def _export_config(src: Path, dst: Path) -> None:
    """Copy a run's config.yaml beside its exported model, its hyperparameter file's path made relative to the
    repository (a trial records the absolute path its workers read; a committed model must not name this
    machine's folders). Anything else is copied as it stands."""
    import yaml

    text = src.read_text()
    cfg = yaml.safe_load(text)
    portable = rr.portable_config(cfg) if isinstance(cfg, dict) else cfg
    if portable != cfg:
        text = yaml.safe_dump(portable, sort_keys=False)
    dst.write_text(text)


def _run_origin(run: dict[str, Any]) -> tuple:
    return run["env"], run["seed"], run["sweep"], run["configuration"]


def _export_origin(dst: Path) -> tuple | None:
    """The (env, seed, sweep, configuration) the model at ``dst`` was exported from, as its config names them;
    None where there is no model or config there."""
    import yaml

    cfg_file = dst.with_name(dst.stem + ".config.yaml")
    if not (dst.is_file() and cfg_file.is_file()):
        return None
    cfg = yaml.safe_load(cfg_file.read_text()) or {}
    sweep = cfg.get("sweep") or {}
    return cfg.get("env"), cfg.get("seed"), sweep.get("name"), sweep.get("configuration")


def _copy_model(src: Path, models_dir: Path, name: str) -> None:
    """Copy the run's model at ``src`` into ``models_dir`` as ``name`` with its statistics, config and logs,
    replacing a model of that name whole."""
    import shutil

    for old in (models_dir / f"{name}.zip", models_dir / f"{name}.vecnormalize.pkl",
                models_dir / f"{name}.config.yaml"):
        old.unlink(missing_ok=True)
    shutil.rmtree(models_dir / f"{name}.tb", ignore_errors=True)
    shutil.copyfile(src, models_dir / f"{name}.zip")
    if (src.parent / "vecnormalize.pkl").is_file():
        shutil.copyfile(src.parent / "vecnormalize.pkl", models_dir / f"{name}.vecnormalize.pkl")
    if (src.parent / "config.yaml").is_file():
        _export_config(src.parent / "config.yaml", models_dir / f"{name}.config.yaml")
    if (src.parent / "tb").is_dir():
        shutil.copytree(src.parent / "tb", models_dir / f"{name}.tb")


def export_reference_models(results: dict[str, Any], models_dir: Path, min_seeds: int = 1) -> list[Path]:
    """Copy each learned row's median-seed run into ``models_dir`` as ``<configuration>-<tier>.zip`` (its
    label's, with ``-severity<s>`` off a ladder tier's default) with its VecNormalize statistics, config and
    TensorBoard logs beside it (`evaluate.py` finds them from the zip's path, as for the committed models),
    and note it in the row (reference_model, reference_seed). A model of the same name there is replaced
    whole (zip, statistics, config, logs: nothing of the old one stays beside the new); two rows that would
    share a name are a ConfigError. Rows with fewer than ``min_seeds`` runs are left out (a grid still
    filling: its median seed would move, and each export is a committed binary). Where the median run is a
    recorded one (its trial dir, and model, gone): its earlier export in ``models_dir`` stands if there is
    one, else the run nearest to it in score of those here, counting the run an earlier stand-in export in
    ``models_dir`` is of (that export then stands), else none; ``reference_note`` says which."""
    models_dir = Path(models_dir)
    if models_dir.exists() and not models_dir.is_dir():
        raise ConfigError(f"--export-models {models_dir} is a file, not a folder")
    models_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for row in results["rows"]:
        if row["kind"] != "learned" or len(row["seeds"]) < min_seeds:
            continue
        runs = row_runs(results, row)
        pick = median_run(runs)
        name = f"{row['agent'].replace('/', '-')}-{TIER_OF[row['env']]}"
        if row["severity"] is not None and row["severity"] != DEFAULT_SEVERITY:
            name += f"-severity{row['severity']:g}"
        dst = models_dir / f"{name}.zip"
        if dst in written:
            raise ConfigError(f"--export-models: two rows would both be {dst} (rename a configuration)")
        copy = True  # False: the export already in models_dir stands
        if not has_model(pick):  # a recorded run: its model went with its trial dir
            origin = _export_origin(dst)  # (its config read once for all the row's runs)
            if origin == _run_origin(pick):  # ... but was exported before: the committed copy stands
                copy = False
            else:
                # the candidates: the runs here, and the run an earlier stand-in export is of (kept there)
                present = [r for r in runs if has_model(r) or _run_origin(r) == origin]
                if not present:
                    row["reference_note"] = (f"the median seed {pick['seed']}'s model is not kept (a recorded run) "
                                             "and no run of this row is here: nothing exported"
                                             + (f"; {dst}, another run's export, stays" if dst.is_file() else ""))
                    continue
                near = min(present, key=lambda r: (abs(r["score_value"] - pick["score_value"]), r["seed"]))
                row["reference_note"] = (f"seed {near['seed']}: of the runs here, the nearest to the median seed "
                                         f"{pick['seed']}, whose model is not kept (a recorded run)")
                pick, copy = near, has_model(near)
                if not copy:  # the earlier stand-in, itself recorded now
                    row["reference_note"] += f"; its earlier export {dst} stands"
        if copy:
            _copy_model(Path(pick["model"]), models_dir, name)
        row.update(reference_model=str(dst), reference_seed=pick["seed"], reference_score=pick["score_value"],
                   reference_score_ci95=pick["score_ci95"])
        written.append(dst)
    return written


def agreement_half_width(ci_a: list[float], ci_b: list[float]) -> float:
    """How far apart two means over independent episodes may lie and still agree: 1.96 sqrt(se_a^2 + se_b^2),
    each standard error read off its 95 % interval (half its width / 1.96)."""
    return 1.96 * float(np.hypot((ci_a[1] - ci_a[0]) / (2 * 1.96), (ci_b[1] - ci_b[0]) / (2 * 1.96)))


def verify_reference_models(results: dict[str, Any], seed: int, episodes: int | None = None) -> list[dict[str, Any]]:
    """Each exported reference model (`export_reference_models`) replayed on other held-out episodes (seeds
    ``seed``, ``seed + 1``, ...; a ConfigError where they overlap the benchmark's): its score there, and
    whether it reproduces the committed one: the difference of two means over independent episodes lies
    within 1.96 sqrt(se_committed^2 + se_fresh^2), each standard error read off its 95 % bootstrap interval
    over episodes (half its width / 1.96). (The committed interval itself would fail an unchanged model about
    one time in six: a fresh mean scatters sqrt(2) times as far from the old as the old from the truth.)"""
    checks = []
    for row in results["rows"]:
        if not row.get("reference_model"):
            continue
        n = episodes or row["episodes"]
        if seed < row["eval_seed"] + row["episodes"] and row["eval_seed"] < seed + n:
            raise ConfigError(f"--verify-seed {seed}: episodes {seed}-{seed + n - 1} overlap the benchmark's "
                              f"{row['eval_seed']}-{row['eval_seed'] + row['episodes'] - 1}; use other seeds")
        (spec,) = parse_agents(f"{row['algo']}={row['reference_model']}")
        again = evaluate_agent(spec, row["env"], n, seed, row.get("world_kwargs") or None)
        score, _ = _score(again, row["env"], row.get("world_kwargs"))
        fresh_ci, _ = _score_cis(again, row["env"], row.get("world_kwargs"))
        committed = row["reference_score"]
        half = agreement_half_width(row["reference_score_ci95"], fresh_ci)
        checks.append({"model": row["reference_model"], "env": row["env"], "seed": seed, "episodes": n,
                       "score": score, "score_ci95": fresh_ci, "committed": committed,
                       "committed_ci95": row["reference_score_ci95"],
                       "agreement_interval": [committed - half, committed + half],
                       "reproduced": bool(abs(score - committed) <= half)})
    results["reference_checks"] = checks
    return checks


RESULT_FILES = ("benchmark.json", "benchmark.md", "benchmark_profile.png", "robustness.png", "learning_curves.png")


def write_results(results: dict[str, Any], out: Path) -> None:
    """The results' files in ``out``, as one set (`pipeline.atomic.file_set`): a kill, a full disk or a second
    writer leaves the old set or a new one whole, never one file of each (a figure this set has none of, such as
    robustness.png without --robustness, is removed with the commit)."""
    public = {**results, "runs": [rr.public_run(r) for r in results["runs"]]}
    with file_set(out, RESULT_FILES) as fs:
        fs.write_text("benchmark.json", json.dumps(public, indent=2))
        fs.write_text("benchmark.md", markdown(results))
        plot_profile(results, fs.path("benchmark_profile.png"))
        if results.get("robustness"):
            plot_robustness(results["robustness"], fs.path("robustness.png"))
        if results.get("learning_curves"):
            plot_learning(results["learning_curves"], fs.path("learning_curves.png"))

"""The benchmark's results: each tier's learned runs against its ceilings and its best classical hunter.

`build_results(sweep_dirs)` evaluates, on every tier a sweep trained on, the same held-out episodes (the
sweep file's evaluation: 200 episodes from seed 10000 for configs/sweeps/benchmark-*.yaml) for

* the references: the reachability bound (`envs.world.ceiling`), the privileged `OracleAgent`, the tier's
  best classical hunter (`pipeline.agent_specs.BEST_CLASSICAL`, chosen on training seeds) and random;
* every finished trial's final model (one row per configuration and tier, pooling its training seeds).

A tier's **score** is the capture rate, or the value rate where its insects' values differ (the forage tier);
"normalized" divides by the reachability bound of the same episodes. A learned row gives per-seed scores,
their IQM with a 95 % stratified bootstrap interval over seeds (rliable; one task), and the probability of
improvement over the best classical hunter: the share of runs whose score beats the classical hunter's on the
same episodes (ties count half: rliable's P(X > Y) against the one score of a deterministic agent), with a
bootstrap interval over runs. The verdict per tier: learning **beats** the classical hunter where that
interval lies above 0.5, **loses** where it lies below, **ties** otherwise; "by" is the difference of the
IQM normalized score and the classical hunter's normalized score, in fractions of the ceiling.

`write_results(results, out)` writes ``benchmark.json``, ``benchmark.md`` and the figures as one set
(`pipeline.atomic.file_set`). `python evaluate.py --benchmark runs/sweeps/benchmark-ppo [more sweep dirs] --out
results`. The parts live beside it: `pipeline.scoring` (scores, intervals, verdicts), `pipeline.result_rows`
(each kind of row), `pipeline.robustness`, `pipeline.benchmark_plots`, `pipeline.benchmark_report` (the
markdown) and `pipeline.reference_models` (exports and their replays).
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

from agents.errors import ConfigError
from envs.hunt.scenarios import TIER_OF

from . import run_records as rr
from .atomic import file_set
from .benchmark_plots import learning_curves, plot_learning, plot_profile, plot_robustness
from .benchmark_report import markdown
from .eval_cache import code_identity
from .result_rows import learned_row, reference_row, trial_run
from .robustness import robustness
from .scoring import REFERENCES, verdict
from .sweep import RESULTS
from .sweep_report import load_results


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
            runs.append(trial_run(t, name, run_dir, episodes, seed, cache_dir))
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
        refs = {name: reference_row(name, env_id, first["episodes"], first["eval_seed"], kw, cache_dir)
                for name in REFERENCES}
        rows += refs.values()
        for (e, w, sweep, cname), group in groups.items():
            if (e, w) != (env_id, world):
                continue
            label = cname if len(names[(e, w, cname)]) == 1 else f"{sweep}/{cname}"
            row = learned_row(label, sorted(group, key=lambda r: r["seed"]), refs["classical"], reps,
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

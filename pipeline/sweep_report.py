"""Evaluate a finished sweep across its seeds: per-run capture rates, IQM / mean / median / optimality gap
with stratified bootstrap intervals (pipeline/stats.py), reference agents on the same episodes, and the
trials that failed or were retried. Writes ``sweep_report.json``, ``sweep_report.md`` and ``sweep_iqm.png``.

Each finished trial's final ``model.zip`` plays the same held-out episodes (seeds ``seed``, ``seed + 1``, ...)
as every other run and the references, so differences between runs are the runs', not the insects'.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from agents.errors import ConfigError

from .agent_specs import AgentSpec
from .evaluation import evaluate_agent
from .formatting import figure, figure_ci, interval
from .stats import aggregate
from .sweep import FAILED_OUTCOMES, RESULTS, trial_error, trial_status

METRIC_NAMES = ("iqm", "mean", "median", "optimality_gap")


def load_results(sweep_dir: Path) -> dict[str, Any]:
    path = Path(sweep_dir) / RESULTS
    if not path.is_file():
        raise ConfigError(f"not a sweep dir (no {RESULTS}): {sweep_dir}")
    return json.loads(path.read_text())


def evaluate_sweep(sweep_dir: Path, episodes: int | None = None, seed: int | None = None,
                   references: list[AgentSpec] | None = None, env_ids: list[str] | None = None,
                   reps: int = 5000) -> dict[str, Any]:
    sweep_dir = Path(sweep_dir)
    summary = load_results(sweep_dir)
    episodes = episodes or summary["evaluation"]["episodes"]
    seed = summary["evaluation"]["seed"] if seed is None else seed
    trials = [t for t in summary["trials"] if env_ids is None or t["env"] in env_ids]
    for t in trials:  # the run dirs are the truth: a trial finished since (resumed by hand, say) counts
        if t["status"] != "done":
            st = trial_status(sweep_dir / t["run_dir"])
            if st["status"] == "done":
                t.update(st)
                t.pop("final_error", None)
    if not trials:
        raise ConfigError(f"the sweep in {sweep_dir} has no trials on {env_ids}")
    runs = []
    for t in trials:
        if t["status"] != "done":
            continue
        model = sweep_dir / t["run_dir"] / "model.zip"
        row = evaluate_agent(AgentSpec(f"{t['configuration']}:s{t['seed']}", t["algo"], model), t["env"],
                             episodes, seed)
        runs.append({"trial": t["trial"], "configuration": t["configuration"], "env": t["env"], "seed": t["seed"],
                     **{k: row[k] for k in ("capture_rate", "capture_rate_ci95", "success_rate",
                                            "mean_time_to_first_capture_s", "mean_return")}})
    envs_in_order = list(dict.fromkeys(t["env"] for t in trials))
    by_cfg: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in runs:
        by_cfg[r["configuration"]][r["env"]].append(r["capture_rate"])
    per_env, overall = [], []
    for cname, tasks in by_cfg.items():
        for env_id in envs_in_order:
            if env_id in tasks:
                scores = np.array(tasks[env_id])
                per_env.append({"configuration": cname, "env": env_id, "n_runs": len(scores),
                                "scores": [round(float(s), 4) for s in scores], **aggregate([scores], reps, seed)})
        overall.append({"configuration": cname, "envs": [e for e in envs_in_order if e in tasks],
                        "n_runs": sum(len(v) for v in tasks.values()),
                        **aggregate([np.array(v) for v in tasks.values()], reps, seed)})
    refs = [evaluate_agent(spec, env_id, episodes, seed) for env_id in envs_in_order for spec in (references or [])]
    return {
        "sweep": summary["sweep"], "sweep_dir": str(sweep_dir), "episodes": episodes, "seed": seed,
        "score": "capture rate (caught / spawned) per run, averaged over its episodes", "bootstrap_reps": reps,
        "per_env": per_env, "overall": overall, "runs": runs,
        "references": [{k: r[k] for k in ("agent", "env", "capture_rate", "capture_rate_ci95", "success_rate",
                                          "mean_time_to_first_capture_s")} for r in refs],
        "failed": [{"trial": t["trial"], "attempts": len(t["attempts"]), "error": trial_error(t)}
                   for t in trials if t["status"] == "failed"],
        "unfinished": [{"trial": t["trial"], "status": t["status"], "attempts": len(t["attempts"])}
                       for t in trials if t["status"] in ("pending", "unfinished")],
        "recorded": [t["trial"] for t in trials if t["status"] == "recorded"],
        "retried": [{"trial": t["trial"], "attempts": len(t["attempts"]),
                     "lost": [a["error"] for a in t["attempts"][:-1] if a["outcome"] in FAILED_OUTCOMES]}
                    for t in trials if t["retries"]],
    }


def _ci(m: list[float]) -> str:
    return figure_ci(m[0], m[1:])


def markdown(report: dict[str, Any]) -> str:
    lines = [f"# Sweep {report['sweep']}", "",
             f"{report['episodes']} held-out episodes per run (seeds {report['seed']}+); score = "
             f"{report['score']}. Intervals: 95% stratified bootstrap over runs ({report['bootstrap_reps']} "
             "resamples), rliable style.", "",
             "Definitions are rliable's: IQM pools all runs (the mean of the middle 50 %); mean and median are "
             "across envs of each env's mean over runs (within one env the median is its mean, so it is left "
             "out there); optimality gap = 1 - mean of min(score, 1).", "",
             "## Per env", "",
             "| configuration | env | runs | IQM | mean | optimality gap | per-seed scores |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for g in report["per_env"]:
        metrics = " | ".join(_ci(g[m]) for m in ("iqm", "mean", "optimality_gap"))
        scores = ", ".join(f"{s:.3f}" for s in g["scores"])
        lines.append(f"| {g['configuration']} | {g['env']} | {g['n_runs']} | {metrics} | {scores} |")
    lines += ["", "## Across envs (stratified by env)", "",
              "| configuration | envs | runs | IQM | mean | median | optimality gap |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for g in report["overall"]:
        metrics = " | ".join(_ci(g[m]) for m in METRIC_NAMES)
        lines.append(f"| {g['configuration']} | {len(g['envs'])} | {g['n_runs']} | {metrics} |")
    if report["references"]:
        lines += ["", "## References (same episodes)", "", "| agent | env | capture rate | 95% CI (episodes) |",
                  "| --- | --- | --- | --- |"]
        for r in report["references"]:
            lo, hi = r["capture_rate_ci95"]
            lines.append(f"| {r['agent']} | {r['env']} | {figure(r['capture_rate'])} | {interval([lo, hi])} |")
    lines += ["", "## Trials that failed, were retried or have not finished", ""]
    if not report["failed"] and not report["retried"] and not report["unfinished"]:
        lines.append("None: every trial finished on its first attempt.")
    for f in report["failed"]:
        lines.append(f"- FAILED {f['trial']} after {f['attempts']} attempts: {f['error']} (not in the statistics)")
    for u in report["unfinished"]:
        lines.append(f"- not finished {u['trial']} ({u['status']}, {u['attempts']} attempts; not in the statistics)")
    for r in report["retried"]:
        lines.append(f"- retried {r['trial']}: {r['attempts']} attempts; lost: {'; '.join(r['lost'])}")
    if report["per_env"]:
        lines += ["", "![IQM per configuration and env](sweep_iqm.png)"]
    return "\n".join(lines) + "\n"


def plot(report: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = report["per_env"] + [{**g, "env": "all envs"} for g in report["overall"]]
    fig, ax = plt.subplots(figsize=(7.5, 0.45 * len(groups) + 1.4))
    labelled = set()
    for i, g in enumerate(groups):
        est, lo, hi = g["iqm"]
        ax.plot([lo, hi], [i, i], lw=7, alpha=0.5, solid_capstyle="butt", color=f"C{i % 10}")
        ax.plot([est], [i], "k|", ms=16)
        for j, r in enumerate(x for x in report["references"] if x["env"] == g["env"]):
            mark = "xD+s"[j % 4]
            ax.plot([r["capture_rate"]], [i], mark, color="crimson", ms=7, mfc="none",
                    label=r["agent"] if r["agent"] not in labelled else None)
            labelled.add(r["agent"])
    ax.set_yticks(range(len(groups)), [f"{g['configuration']} / {g['env']}" for g in groups])
    ax.set_xlabel("capture rate: IQM over runs (bar: 95% stratified bootstrap CI)")
    ax.set_xlim(-0.02, 1.02)
    ax.invert_yaxis()
    if labelled:
        ax.legend(loc="lower left", fontsize=8, title="same episodes", title_fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_sweep_report(report: dict[str, Any], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep_report.json").write_text(json.dumps(report, indent=2))
    (out / "sweep_report.md").write_text(markdown(report))
    if report["per_env"]:
        plot(report, out / "sweep_iqm.png")

"""The benchmark's figures and their data: robustness curves, learning curves (IQM over seeds against env steps),
and the performance profile over all tiers (the share of runs, each tier weighted equally, whose normalized
score exceeds tau)."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from envs.hunt.scenarios import SCENARIOS, TIER_OF

from . import run_records as rr
from .atomic import atomic_path
from .scoring import REFERENCES, iqm_ci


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
    points = [iqm_ci(values[:, j], reps, j) if len(curves) > 1 else [float(values[0, j])] * 3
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

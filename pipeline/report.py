"""evaluate.py's report of agents on envs: report.json, report.md, the tables printed, the PNG plots and the
GIFs; and a model's training curve read from its TensorBoard logs."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import envs  # noqa: F401
from envs.creature.params import N_DOF

from .agent_specs import AgentSpec, make_agent
from .formatting import figure, interval


def headline_table(rows: list[dict[str, Any]]) -> str:
    lines = ["| agent | env | capture rate | 95% CI | bound | normalized | 95% CI | success | time to 1st capture (s) "
             "| energy (J) | return |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lo, hi = r["capture_rate_ci95"]
        t = r["mean_time_to_first_capture_s"]
        lines.append(f"| {r['agent']} | {r['env']} | {r['capture_rate']:.3f} | [{lo:.3f}, {hi:.3f}] | "
                     f"{figure(r['reachability_bound'], 'n/a')} | {figure(r['normalized_capture_rate'], 'n/a')} | "
                     f"{interval(r['normalized_capture_rate_ci95'], 'n/a')} | "
                     f"{r['success_rate']:.3f} | {'-' if t is None else f'{t:.2f}'} | {r['mean_energy']:.3f} | "
                     f"{r['mean_return']:.2f} |")
    valued = [r for r in rows if r["value_rate"] != r["capture_rate"] or r["value_bound"] != r["reachability_bound"]]
    if valued:  # the forage tier's prey kinds: the value caught, which its insects' values weight
        lines += ["", "| agent | env | value rate | 95% CI | value bound | normalized value | 95% CI | value caught |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for r in valued:
            lo, hi = r["value_rate_ci95"]
            lines.append(f"| {r['agent']} | {r['env']} | {r['value_rate']:.3f} | [{lo:.3f}, {hi:.3f}] | "
                         f"{figure(r['value_bound'], 'n/a')} | {figure(r['normalized_value_rate'], 'n/a')} | "
                         f"{interval(r['normalized_value_rate_ci95'], 'n/a')} | {r['mean_value_caught']:.2f} |")
    lures = [r for r in rows if r["mean_debris_taken"] > 0]
    if lures:  # the debris tier: floating specks the tongue took for nothing
        lines += ["", "| agent | env | specks taken per episode |", "| --- | --- | --- |"]
        lines += [f"| {r['agent']} | {r['env']} | {r['mean_debris_taken']:.2f} |" for r in lures]
    return "\n".join(lines)


def bounds_table(rows: list[dict[str, Any]]) -> str:
    """One line per env: its episodes' reachability bound (95% CI) and the episodes holding an insect no agent
    could reach."""
    lines = ["| env | episodes | reachability bound | 95% CI | episodes with an unreachable insect |",
             "| --- | --- | --- | --- | --- |"]
    seen = set()
    for r in rows:
        if r["env"] in seen:
            continue
        seen.add(r["env"])
        lines.append(f"| {r['env']} | {r['episodes']} | {figure(r['reachability_bound'], 'n/a')} | "
                     f"{interval(r['reachability_bound_ci95'], 'n/a')} | "
                     f"{figure(r['episodes_with_unreachable_insect'], 'n/a')} |")
    return "\n".join(lines)


def learning_curve(model_path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """(steps, capture rate) from a run's TensorBoard logs: run_dir/tb beside model.zip, or <stem>.tb/."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    for folder in (model_path.parent / "tb", model_path.with_suffix(".tb")):
        files = sorted(folder.glob("**/events.out.tfevents.*")) if folder.is_dir() else []
        steps, values = [], []
        for f in files:
            ea = EventAccumulator(str(f))
            ea.Reload()
            tag = "charts/capture_rate" if "charts/capture_rate" in ea.Tags()["scalars"] else None
            if tag:
                for e in ea.Scalars(tag):
                    steps.append(e.step)
                    values.append(e.value)
        if steps:
            order = np.argsort(steps)
            return np.asarray(steps)[order], np.asarray(values)[order]
    return None


def write_plots(rows: list[dict[str, Any]], specs: list[AgentSpec], out: Path) -> list[str]:
    """capture_rate.png (bars with their value written on them, so a zero bar still shows, and each env's
    reachability bound dashed across its bars), time_to_capture.png (integer episode counts; agents without a
    catch named in the plot) and learning_curves.png (the models' training curves; a model without a logged
    curve is named, not dropped). Legends sit outside the axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    names = []
    env_ids = list(dict.fromkeys(r["env"] for r in rows))
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    fig, ax = plt.subplots(figsize=(8, 4))
    width = 0.8 / max(len(agents), 1)
    for i, a in enumerate(agents):
        xs, ys, err = [], [], [[], []]
        for j, e in enumerate(env_ids):
            r = next((r for r in rows if r["agent"] == a and r["env"] == e), None)
            if r:
                xs.append(j + i * width)
                ys.append(r["capture_rate"])
                err[0].append(r["capture_rate"] - r["capture_rate_ci95"][0])
                err[1].append(r["capture_rate_ci95"][1] - r["capture_rate"])
        bars = ax.bar(xs, ys, width, yerr=err, capsize=3, label=a, edgecolor="black", linewidth=0.5)
        ax.bar_label(bars, fmt="%.2f", fontsize=7, padding=2)
    for j, e in enumerate(env_ids):  # each env's reachability bound across its group of bars
        r = next(r for r in rows if r["env"] == e)
        if r["reachability_bound"] is None:  # evasion: no bound
            continue
        ax.hlines(r["reachability_bound"], j - width / 2, j + 0.8 - width / 2, colors="black", linestyles="dashed",
                  linewidth=1, label="reachability bound" if j == 0 else None)
    ax.set_xticks([j + 0.4 - width / 2 for j in range(len(env_ids))], env_ids)
    ax.set_ylabel("capture rate (95% CI)")
    ax.set_ylim(0, 1.12)
    names.append(_save(fig, ax, out / "capture_rate.png"))
    fig, ax = plt.subplots(figsize=(8, 4))
    for r in rows:
        if r["times_to_first_capture_s"]:
            ax.hist(r["times_to_first_capture_s"], bins=20, histtype="step", label=f"{r['agent']} {r['env']}")
    none = [f"{r['agent']} on {r['env']}" for r in rows if not r["times_to_first_capture_s"]]
    if none:
        ax.text(0.98, 0.97, "no catch: " + "; ".join(none), transform=ax.transAxes, ha="right", va="top",
                fontsize=7, wrap=True)
    ax.set_xlabel("time to first capture (s)")
    ax.set_ylabel("episodes")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    names.append(_save(fig, ax, out / "time_to_capture.png", legend_size=7))
    models = [s for s in specs if s.path is not None]
    if models:
        curves = [(s.name, learning_curve(s.path)) for s in models]
        fig, ax = plt.subplots(figsize=(8, 4))
        for n, c in curves:
            if c is not None:
                ax.plot(c[0], c[1], label=n, marker="." if len(c[0]) < 20 else None)
        missing = [n for n, c in curves if c is None]
        if missing:
            ax.text(0.02, 0.97, "no training curve logged: " + ", ".join(missing), transform=ax.transAxes,
                    va="top", fontsize=7)
        ax.set_xlabel("env steps")
        ax.set_ylabel("training capture rate")
        names.append(_save(fig, ax, out / "learning_curves.png"))
    return names


def _save(fig, ax, path: Path, legend_size: int = 8) -> str:
    """The legend outside the axes (never over the data), then the PNG; returns its file name."""
    import matplotlib.pyplot as plt

    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=legend_size, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path.name


def write_video(spec: AgentSpec, env_id: str, seed: int, out: Path, env_kwargs: dict[str, Any] | None = None,
                every: int = 2) -> Path:
    """A GIF of one whole episode of ``spec`` on ``env_id``: every ``every``-th step to its end, played at
    real time (each frame lasts ``every`` control periods)."""
    from PIL import Image

    env = gym.make(env_id, render_mode="rgb_array", **{**spec.env_kwargs, **(env_kwargs or {})})
    agent = make_agent(spec, env, seed)
    obs, _ = env.reset(seed=seed)
    frames, start = [Image.fromarray(env.render())], True
    for t in range(gym.spec(env_id).max_episode_steps):
        batched = {k: v[None] for k, v in obs.items()} if isinstance(obs, dict) else obs[None]
        action, _ = agent.predict(batched, episode_start=np.array([start]))
        obs, _, term, trunc, _ = env.step(np.asarray(action).reshape(-1)[:N_DOF])
        start = False
        if (t + 1) % every == 0 or term or trunc:
            frames.append(Image.fromarray(env.render()))
        if term or trunc:
            break
    ms = round(1000 * every * env.unwrapped.config.control_dt)
    env.close()
    path = out / f"video-{spec.name.replace(':', '_').replace('/', '_')}.gif"
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=ms, loop=0)
    return path


def write_report(rows: list[dict[str, Any]], specs: list[AgentSpec], out: Path, seed: int, episodes: int,
                 videos: list[Path]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    bounds = {}
    for r in rows:
        bounds.setdefault(r["env"], {k: r[k] for k in ("reachability_bound", "reachability_bound_ci95",
                                                        "episodes_with_unreachable_insect")})
    data = {"results": rows, "seed": seed, "episodes": episodes, "reachability_bound": bounds,
            "agents": [s.name for s in specs],
            "models": {s.name: str(s.path) for s in specs if s.path is not None},
            "envs": list(dict.fromkeys(r["env"] for r in rows))}
    (out / "report.json").write_text(json.dumps(data, indent=2))
    plots = write_plots(rows, specs, out)
    md = [f"# AmphibianHunt evaluation\n\n{episodes} episodes per agent and env, seeds {seed}..{seed + episodes - 1}."
          " Capture rate = caught / spawned insects per episode, averaged; 95% bootstrap interval. Bound = the"
          " reachability bound of the same episodes (the fraction of their insects any agent could catch, with a"
          " generous body: docs/benchmark.md, \"Ceilings\"); normalized = capture rate / bound, with a paired"
          " bootstrap interval.\n",
          headline_table(rows), "", bounds_table(rows), ""]
    md += [f"![{p}]({p})\n" for p in plots]
    md += [f"![{v.name}]({v.name})\n" for v in videos]
    (out / "report.md").write_text("\n".join(md))

"""Evaluate agents on AmphibianHunt envs and write reports (report.json, report.md, PNG plots, videos).

An episode's capture rate is caught / spawned insects; a row averages it over episodes with a 95% bootstrap
interval. Each agent plays the first episode of N envs seeded seed, seed+1, ... on the native vector env, so
every agent meets the same insects, and a given seed gives the same report.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import envs  # noqa: F401
from envs.hunt import SCENARIOS

from .rl import TIER_OF, ConfigError, PolicyAgent
from .servo import VisualServoAgent
from .stats import mean, stratified_bootstrap_ci

ENV_IDS = set(TIER_OF)


class RandomAgent:
    """Uniform random actions from a seeded Generator."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        n = obs.shape[0] if obs.ndim > 1 else 1
        a = self.rng.uniform(-1, 1, (n, 7)).astype(np.float32)
        return (a if obs.ndim > 1 else a[0]), state


@dataclass
class AgentSpec:
    name: str
    kind: str  # servo, random, ppo, sac
    path: Path | None = None


def parse_agents(text: str) -> list[AgentSpec]:
    specs = []
    for item in [t.strip() for t in text.split(",") if t.strip()]:
        if item in ("servo", "random"):
            specs.append(AgentSpec(item, item))
            continue
        kind, sep, path = item.partition("=")
        if not sep or kind not in ("ppo", "sac"):
            raise ConfigError(f"unknown agent {item!r}; use servo, random, ppo=PATH or sac=PATH")
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"model not found: {p}")
        specs.append(AgentSpec(f"{kind}:{p.stem}", kind, p))
    if not specs:
        raise ConfigError("no agents given")
    return specs


def make_agent(spec: AgentSpec, env: Any, seed: int):
    if spec.kind == "servo":
        return VisualServoAgent.from_env(env)
    if spec.kind == "random":
        return RandomAgent(seed)
    return PolicyAgent.load(spec.path)


def bootstrap_ci(x: np.ndarray, seed: int, n: int = 10_000) -> list[float]:
    """95% percentile bootstrap interval of the mean over episodes (agents.stats, one task)."""
    return list(stratified_bootstrap_ci([x], mean, reps=n, seed=seed)[1:])


def evaluate_agent(spec: AgentSpec, env_id: str, episodes: int, seed: int) -> dict[str, Any]:
    max_steps = SCENARIOS[TIER_OF[env_id]]["max_episode_steps"]
    env = gym.make_vec(env_id, num_envs=episodes, vectorization_mode="vector_entry_point")
    agent = make_agent(spec, env, seed)
    obs, _ = env.reset(seed=seed)
    start = np.ones(episodes, dtype=bool)
    done = np.zeros(episodes, dtype=bool)
    rate, success = np.zeros(episodes), np.zeros(episodes, dtype=bool)
    first, energy, ret = np.full(episodes, np.nan), np.zeros(episodes), np.zeros(episodes)
    for _ in range(max_steps + 1):
        action, _ = agent.predict(obs, episode_start=start)
        obs, reward, term, trunc, info = env.step(action)
        ret += np.where(done, 0.0, reward)
        start = term | trunc
        ended = start & ~done
        if ended.any():
            rate[ended] = info["captures"][ended] / info["insects_spawned"][ended]
            success[ended] = info["is_success"][ended]
            energy[ended] = info["energy"][ended]
            fc = info["first_capture_step"][ended]
            first[ended] = np.where(fc >= 0, fc * env.config.control_dt, np.nan)
            done |= ended
        if done.all():
            break
    env.close()
    caught = ~np.isnan(first)
    return {
        "agent": spec.name, "env": env_id, "episodes": episodes, "capture_rate": float(rate.mean()),
        "capture_rate_ci95": bootstrap_ci(rate, seed), "success_rate": float(success.mean()),
        "mean_time_to_first_capture_s": float(first[caught].mean()) if caught.any() else None,
        "mean_energy": float(energy.mean()), "mean_return": float(ret.mean()),
        "times_to_first_capture_s": [round(float(t), 4) for t in first[caught]],
    }


def headline_table(rows: list[dict[str, Any]]) -> str:
    lines = ["| agent | env | capture rate | 95% CI | success | time to 1st capture (s) | energy (J) | return |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lo, hi = r["capture_rate_ci95"]
        t = r["mean_time_to_first_capture_s"]
        lines.append(f"| {r['agent']} | {r['env']} | {r['capture_rate']:.3f} | [{lo:.3f}, {hi:.3f}] | "
                     f"{r['success_rate']:.3f} | {'-' if t is None else f'{t:.2f}'} | {r['mean_energy']:.3f} | "
                     f"{r['mean_return']:.2f} |")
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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    env_ids = list(dict.fromkeys(r["env"] for r in rows))
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    fig, ax = plt.subplots(figsize=(7, 4))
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
        ax.bar(xs, ys, width, yerr=err, capsize=3, label=a)
    ax.set_xticks([j + 0.4 - width / 2 for j in range(len(env_ids))], env_ids)
    ax.set_ylabel("capture rate (95% CI)")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "capture_rate.png", dpi=100)
    plt.close(fig)
    names.append("capture_rate.png")
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in rows:
        if r["times_to_first_capture_s"]:
            ax.hist(r["times_to_first_capture_s"], bins=20, histtype="step", label=f"{r['agent']} {r['env']}")
    ax.set_xlabel("time to first capture (s)")
    ax.set_ylabel("episodes")
    if ax.has_data():
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "time_to_capture.png", dpi=100)
    plt.close(fig)
    names.append("time_to_capture.png")
    curves = [(s.name, learning_curve(s.path)) for s in specs if s.path is not None]
    curves = [(n, c) for n, c in curves if c is not None]
    if curves:
        fig, ax = plt.subplots(figsize=(7, 4))
        for n, (steps, vals) in curves:
            ax.plot(steps, vals, label=n)
        ax.set_xlabel("env steps")
        ax.set_ylabel("training capture rate")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "learning_curves.png", dpi=100)
        plt.close(fig)
        names.append("learning_curves.png")
    return names


def write_video(spec: AgentSpec, env_id: str, seed: int, out: Path, max_frames: int = 250) -> Path:
    """A GIF of one episode (every second step) of ``spec`` on ``env_id``."""
    from PIL import Image

    env = gym.make(env_id, render_mode="rgb_array")
    agent = make_agent(spec, env, seed)
    obs, _ = env.reset(seed=seed)
    frames, start = [], True
    for t in range(SCENARIOS[TIER_OF[env_id]]["max_episode_steps"]):
        batched = obs[None] if not isinstance(obs, dict) else obs
        action, _ = agent.predict(batched, episode_start=np.array([start]))
        obs, _, term, trunc, _ = env.step(np.asarray(action).reshape(-1)[:7])
        start = False
        if t % 2 == 0 and len(frames) < max_frames:
            frames.append(Image.fromarray(env.render()))
        if term or trunc:
            break
    env.close()
    path = out / f"video-{spec.name.replace(':', '_')}.gif"
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=40, loop=0)
    return path


def write_report(rows: list[dict[str, Any]], specs: list[AgentSpec], out: Path, seed: int, episodes: int,
                 videos: list[Path]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    data = {"results": rows, "seed": seed, "episodes": episodes,
            "agents": [s.name for s in specs], "envs": list(dict.fromkeys(r["env"] for r in rows))}
    (out / "report.json").write_text(json.dumps(data, indent=2))
    plots = write_plots(rows, specs, out)
    md = [f"# AmphibianHunt evaluation\n\n{episodes} episodes per agent and env, seeds {seed}..{seed + episodes - 1}."
          " Capture rate = caught / spawned insects per episode, averaged; 95% bootstrap interval.\n",
          headline_table(rows), ""]
    md += [f"![{p}]({p})\n" for p in plots]
    md += [f"![{v.name}]({v.name})\n" for v in videos]
    (out / "report.md").write_text("\n".join(md))

"""Evaluate agents on AmphibianHunt envs and write reports (report.json, report.md, PNG plots, videos).

An episode's capture rate is caught / spawned insects; a row averages it over episodes with a 95% bootstrap
interval. Each agent plays the first episode of N envs seeded seed, seed+1, ... on the native vector env, so
every agent meets the same insects, and a given seed gives the same report. Each row also carries the
reachability bound of those episodes (`envs.world.ceiling`: the fraction of their insects any agent could
catch) and its normalized capture rate, capture rate / bound, with a paired bootstrap interval.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import envs  # noqa: F401
from agents import OracleAgent, RandomAgent, VisualServoAgent
from agents.errors import ConfigError
from agents.planner import ORDERS
from agents.policy import ALGO_NAMES, model_algo, model_config
from agents.servo import DELAYS, SCREENS, SEARCHES, TARGET_ORDERS, TRACKERS, TRIANGULATIONS
from envs.creature import CreatureModel
from envs.creature.params import N_DOF
from envs.hunt.introspect import hunt_batch, true_states
from envs.hunt.scenarios import TIER_OF
from envs.world import head_position
from envs.world.ceiling import BoundRefused, ReachModel, reachability

from .stats import capture_rate, mean, normalized_capture_rate_ci, stratified_bootstrap_ci

ENV_IDS = set(TIER_OF)
BUILT_IN = ("servo", "random", "oracle")  # agents without a model file
# built-in agents with options (``servo:ORDER+TRACKER+DELAY+SEARCH+TRIANGULATION+SCREEN``, any of them alone,
# ``oracle:ORDER``): for each option, in the order a name lists them, its keyword, its name in messages and its
# choices
WITH_OPTIONS = {"servo": (("target_order", "servo target order", TARGET_ORDERS),
                          ("tracker", "servo tracker", TRACKERS),
                          ("delay", "servo delay handling", DELAYS),
                          ("search", "servo search", SEARCHES),
                          ("triangulation", "servo triangulation", TRIANGULATIONS),
                          ("screen", "servo screen", SCREENS)),
                "oracle": (("order", "oracle order", ORDERS),)}


TRAINING_ONLY_KWARGS = ("severity_levels",)  # env keywords of a run that its evaluation leaves out

# the strongest classical hunter of each tier: the servo variant that caught most on the tier's training seeds
# 0-99 at severity 1 (docs/servo.md, "The classical reference per tier"); the benchmark's classical reference,
# never the privileged oracle. The base tiers' is the servo itself (docs/servo.md, "Classical variants").
BEST_CLASSICAL = {
    "easy": "servo", "standard": "servo", "hard": "servo",
    "erratic": "servo:earliest_exit+imm", "evasive": "servo:earliest_exit+imm", "waves": "servo:earliest_exit+imm",
    "leaves": "servo", "latency": "servo:earliest_exit+imm+predict", "dusk": "servo:imm+sweep+exact",
    "canopy": "servo:imm+exact", "forage": "servo:imm", "current": "servo:predict",
    "debris": "servo:imm+exact+height",
}


def _parse_options(item: str, kind: str, text: str) -> tuple[str, dict[str, str]]:
    """``KIND:A+B`` -> (its name, with the options in `WITH_OPTIONS` order, and {keyword: choice}), or a
    ConfigError naming the option (or the options a token could have been)."""
    slots = WITH_OPTIONS[kind]
    options: dict[str, str] = {}
    for token in text.split("+"):
        slot = next((s for s in slots if token in s[2]), None)
        if slot is None:
            if len(slots) == 1:
                keyword, what, choices = slots[0]
                raise ConfigError(f"unknown {what} {token!r} in {item!r}; use one of {list(choices)}")
            allowed = "; ".join(f"{what} ({keyword}) one of {list(choices)}" for keyword, what, choices in slots)
            raise ConfigError(f"unknown {' or '.join(s[1] for s in slots)} {token!r} in {item!r}; give at most one "
                              f"of each, joined by '+': {allowed}")
        keyword, what, _ = slot
        if keyword in options:
            raise ConfigError(f"{what} given twice in {item!r} ({options[keyword]!r} and {token!r})")
        options[keyword] = token
    name = "+".join(options[s[0]] for s in slots if s[0] in options)
    return f"{kind}:{name}", options


@dataclass
class AgentSpec:
    name: str  # unique in a report: servo, random, ppo:ppo-standard, ppo:run-a/model
    kind: str  # servo, random, oracle, ppo, sac (for a model: the algorithm that wrote it)
    path: Path | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # a model's obs/action modes (its run config)
    options: dict[str, Any] = field(default_factory=dict)  # the agent's own: oracle:ORDER -> {"order": ORDER}


def parse_agents(text: str) -> list[AgentSpec]:
    """``servo,random,oracle,ppo=PATH,sac=PATH``: each agent once, each model under the algorithm that wrote
    it (read from its config or zip) and a name unique in the report (the run dir joins the file name when two
    models share one). ``oracle:ORDER`` is the oracle with another target order (agents.oracle.ORDERS),
    ``servo:ORDER`` the servo with another target choice from its own tracks (agents.servo.TARGET_ORDERS),
    ``servo:TRACKER`` with another tracker (agents.servo.TRACKERS: ``imm``), ``servo:DELAY`` with its eyes'
    latency handled (agents.servo.DELAYS: ``predict``), ``servo:SEARCH`` searching where it sees nothing
    (agents.servo.SEARCHES: ``sweep``), ``servo:TRIANGULATION`` triangulating through the exact refraction
    (agents.servo.TRIANGULATIONS: ``exact``), ``servo:SCREEN`` hunting only the tracks above the water
    (agents.servo.SCREENS: ``height``), or any of them joined by ``+`` (named in that order:
    ``servo:imm+earliest_exit`` is ``servo:earliest_exit+imm``)."""
    specs = []
    for item in [t.strip() for t in text.split(",") if t.strip()]:
        if item in BUILT_IN:
            specs.append(AgentSpec(item, item))
            continue
        kind, colon, rest = item.partition(":")
        if colon and kind in WITH_OPTIONS:
            name, options = _parse_options(item, kind, rest)
            specs.append(AgentSpec(name, kind, options=options))
            continue
        kind, sep, path = item.partition("=")
        if not sep or kind not in ALGO_NAMES:
            raise ConfigError(f"unknown agent {item!r}; use {', '.join(BUILT_IN)}, servo:ORDER[+TRACKER], "
                              f"oracle:ORDER or ALGO=PATH with ALGO one of {sorted(ALGO_NAMES)}")
        p = Path(path)
        cfg = model_config(p)
        algo = model_algo(p, cfg)
        if algo != kind:
            raise ConfigError(f"{item}: {p} is a {algo} model, not {kind} (write {algo}={p})")
        # the run's env keywords, less its training distribution over severities (an evaluation plays one)
        kwargs = {k: v for k, v in (cfg.get("env_kwargs") or {}).items() if k not in TRAINING_ONLY_KWARGS}
        specs.append(AgentSpec(f"{kind}:{p.stem}", kind, p, kwargs))
    if not specs:
        raise ConfigError("no agents given")
    shared = {s.name for s in specs if s.path is not None and sum(t.name == s.name for t in specs) > 1}
    seen: dict[str, AgentSpec] = {}
    for spec in specs:
        if spec.name in shared:
            spec.name = f"{spec.kind}:{spec.path.resolve().parent.name}/{spec.path.stem}"
        if spec.name in seen:
            raise ConfigError(f"agent {spec.name} is given twice" + (
                f" ({spec.path})" if spec.path is not None else ""))
        seen[spec.name] = spec
    return specs


def make_agent(spec: AgentSpec, env: Any, seed: int, env_id: str = ""):
    if spec.kind == "servo":
        return VisualServoAgent.from_env(env, **spec.options)
    if spec.kind == "random":
        return RandomAgent(seed)
    if spec.kind == "oracle":
        return OracleAgent.from_env(env, **spec.options)
    from agents.policy import PolicyAgent  # torch only for a learned hunter

    agent = PolicyAgent.load(spec.path)
    if hasattr(env, "single_observation_space"):
        agent.check_spaces(env, f"{spec.name} ({spec.path})", env_id)
    return agent


def bootstrap_ci(x: np.ndarray, seed: int, n: int = 10_000) -> list[float]:
    """95% percentile bootstrap interval of the mean over episodes (pipeline.stats, one task)."""
    return list(stratified_bootstrap_ci([x], mean, reps=n, seed=seed)[1:])


_BOUNDS: dict[str, tuple[np.ndarray, np.ndarray]] = {}


def bound_refusal(env: Any) -> str | None:
    """Why `episode_bounds` cannot bound this env's episodes, or None where its world is inside the bound's
    model: the model refuses evading insects (their paths depend on the agent:
    `envs.world.ceiling.EVASIVE_REFUSAL`), insects that outrun the body, a body without drag
    (`envs.world.ceiling.BoundRefused`). With erratic flight `episode_bounds` may still refuse the speeds some
    episode's own paths reach."""
    config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
    try:
        ReachModel.from_config(config, max_episode_steps=1)  # its refusals do not depend on the horizon
    except BoundRefused as exc:
        return str(exc)
    return None


def has_bound(env: Any) -> bool:
    """Whether `episode_bounds` can bound this env's episodes (`bound_refusal`)."""
    return bound_refusal(env) is None


def episode_bounds(env: Any, env_id: str) -> np.ndarray:
    """(E, 3) per episode of a freshly reset (native vector) env: insects spawned, the most any agent could
    catch, and those catchable one at a time (`envs.world.ceiling`, over the registered time limit). Cached
    by the episodes' first states, so every agent of a report shares one computation. A ValueError where
    the bound's model refuses the world (`bound_refusal`)."""
    return _episode_reach(env, env_id)[0]


def episode_value_bounds(env: Any, env_id: str) -> np.ndarray:
    """(E, 2) per episode of a freshly reset (native vector) env: the value of its insects and the most value
    any agent could catch (`envs.world.ceiling.reachability_values`; the counts where every insect is worth
    1). Cached with `episode_bounds`."""
    return _episode_reach(env, env_id)[1]


def _episode_reach(env: Any, env_id: str) -> tuple[np.ndarray, np.ndarray]:
    """(`episode_bounds`, `episode_value_bounds`), one computation, cached."""
    S = true_states(env)
    config = env.unwrapped.config if hasattr(env, "unwrapped") else env.config
    model = ReachModel.from_config(config, gym.spec(env_id).max_episode_steps)
    # erratic flight: the bound flies the insects on the episodes' own draws (replayed, the env's untouched)
    noise = hunt_batch(env)[1].flight_noise(range(len(S)), model.steps) if model.erratic else None
    key = repr(model) + S[["pos", "vel", "alive", "q", "value"]].tobytes().hex()
    if noise is not None:
        key += hashlib.sha256(noise.tobytes()).hexdigest()
    if key not in _BOUNDS:
        if len(_BOUNDS) > 64:
            _BOUNDS.clear()
        head = head_position(CreatureModel(config.creature), S["q"])
        alive = S["alive"].astype(bool)
        _BOUNDS[key] = reachability(model, S["pos"], S["vel"], alive, head, S["value"], noise)
    return _BOUNDS[key]


def evaluate_agent(spec: AgentSpec, env_id: str, episodes: int, seed: int, env_kwargs: dict[str, Any] | None = None,
                   progress: bool = False) -> dict[str, Any]:
    """One agent's row on ``episodes`` envs seeded seed, seed+1, ...; ``env_kwargs`` (evaluate.py --env-kwargs)
    override the model's own (its run config's obs_mode, action_mode); ``progress`` shows a bar of finished
    episodes on stderr."""
    max_steps = gym.spec(env_id).max_episode_steps  # the registered time limit
    kwargs = {**spec.env_kwargs, **(env_kwargs or {})}
    if "severity_levels" in kwargs:
        raise ConfigError("env kwargs: severity_levels is a training distribution; evaluate at one severity "
                          "(severity=...)")
    try:
        env = gym.make_vec(env_id, num_envs=episodes, vectorization_mode="vector_entry_point", **kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"env kwargs {kwargs} for {env_id}: {exc}") from exc
    agent = make_agent(spec, env, seed, env_id)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=episodes, desc=f"{spec.name} on {env_id}", unit="ep", leave=False)
    obs, _ = env.reset(seed=seed)
    counts = values = None
    refusal = bound_refusal(env)  # e.g. evasion: no sound bound, so the row has none
    if refusal is None:
        try:
            counts, values = episode_bounds(env, env_id), episode_value_bounds(env, env_id)
        except BoundRefused as exc:  # erratic flight: an episode's own paths outrun the body
            refusal = str(exc)
    bound = None if counts is None else counts[:, 1] / np.maximum(counts[:, 0], 1)
    value_bound = None if values is None else values[:, 1] / np.maximum(values[:, 0], 1e-12)
    start = np.ones(episodes, dtype=bool)
    done = np.zeros(episodes, dtype=bool)
    rate, success = np.zeros(episodes), np.zeros(episodes, dtype=bool)
    value_rate, value_caught, debris = np.zeros(episodes), np.zeros(episodes), np.zeros(episodes)
    first, energy, ret = np.full(episodes, np.nan), np.zeros(episodes), np.zeros(episodes)
    for _ in range(max_steps + 1):
        action, _ = agent.predict(obs, episode_start=start)
        obs, reward, term, trunc, info = env.step(action)
        ret += np.where(done, 0.0, reward)
        start = term | trunc
        ended = start & ~done
        if ended.any():
            rate[ended] = capture_rate(info["captures"][ended], info["insects_spawned"][ended])
            success[ended] = info["is_success"][ended]
            value_caught[ended] = info["value_caught"][ended]
            debris[ended] = info["debris_taken"][ended]
            value_rate[ended] = info["value_caught"][ended] / np.maximum(info["value_spawned"][ended], 1e-12)
            energy[ended] = info["energy"][ended]
            fc = info["first_capture_step"][ended]
            first[ended] = np.where(fc >= 0, fc * env.config.control_dt, np.nan)
            done |= ended
            if bar is not None:
                bar.update(int(ended.sum()))
        if done.all():
            break
    env.close()
    if bar is not None:
        bar.close()
    caught = ~np.isnan(first)
    norm = (None, None, None) if bound is None else normalized_capture_rate_ci(rate, bound, reps=10_000, seed=seed)
    vnorm = (None, None, None) if value_bound is None else normalized_capture_rate_ci(value_rate, value_bound,
                                                                                     reps=10_000, seed=seed)
    return {
        "agent": spec.name, "algo": spec.kind, "model": None if spec.path is None else str(spec.path),
        "env_kwargs": kwargs, "env": env_id, "episodes": episodes, "capture_rate": float(rate.mean()),
        "capture_rate_ci95": bootstrap_ci(rate, seed),
        "reachability_bound": None if bound is None else float(bound.mean()),
        "bound_refusal": refusal,  # why there is no bound (None where there is one)
        "reachability_bound_ci95": None if bound is None else bootstrap_ci(bound, seed),
        "episodes_with_unreachable_insect": None if counts is None else float((counts[:, 2] < counts[:, 0]).mean()),
        "normalized_capture_rate": norm[0], "normalized_capture_rate_ci95": list(norm[1:]),
        # value (the forage tier's prey kinds; equal to the capture figures where every insect is worth 1)
        "value_rate": float(value_rate.mean()), "value_rate_ci95": bootstrap_ci(value_rate, seed),
        "mean_value_caught": float(value_caught.mean()),
        "value_bound": None if value_bound is None else float(value_bound.mean()),
        "normalized_value_rate": vnorm[0], "normalized_value_rate_ci95": list(vnorm[1:]),
        "success_rate": float(success.mean()),
        "mean_time_to_first_capture_s": float(first[caught].mean()) if caught.any() else None,
        "mean_energy": float(energy.mean()), "mean_return": float(ret.mean()),
        "mean_debris_taken": float(debris.mean()),  # floating lookalikes struck (the debris tier; 0 elsewhere)
        "times_to_first_capture_s": [round(float(t), 4) for t in first[caught]],
    }


def _f3(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.3f}"


def _ci3(ci: list | None) -> str:
    return "n/a" if ci is None or ci[0] is None else f"[{ci[0]:.3f}, {ci[1]:.3f}]"


def headline_table(rows: list[dict[str, Any]]) -> str:
    lines = ["| agent | env | capture rate | 95% CI | bound | normalized | 95% CI | success | time to 1st capture (s) "
             "| energy (J) | return |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lo, hi = r["capture_rate_ci95"]
        t = r["mean_time_to_first_capture_s"]
        lines.append(f"| {r['agent']} | {r['env']} | {r['capture_rate']:.3f} | [{lo:.3f}, {hi:.3f}] | "
                     f"{_f3(r['reachability_bound'])} | {_f3(r['normalized_capture_rate'])} | "
                     f"{_ci3(r['normalized_capture_rate_ci95'])} | "
                     f"{r['success_rate']:.3f} | {'-' if t is None else f'{t:.2f}'} | {r['mean_energy']:.3f} | "
                     f"{r['mean_return']:.2f} |")
    valued = [r for r in rows if r["value_rate"] != r["capture_rate"] or r["value_bound"] != r["reachability_bound"]]
    if valued:  # the forage tier's prey kinds: the value caught, which its insects' values weight
        lines += ["", "| agent | env | value rate | 95% CI | value bound | normalized value | 95% CI | value caught |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for r in valued:
            lo, hi = r["value_rate_ci95"]
            lines.append(f"| {r['agent']} | {r['env']} | {r['value_rate']:.3f} | [{lo:.3f}, {hi:.3f}] | "
                         f"{_f3(r['value_bound'])} | {_f3(r['normalized_value_rate'])} | "
                         f"{_ci3(r['normalized_value_rate_ci95'])} | {r['mean_value_caught']:.2f} |")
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
        lines.append(f"| {r['env']} | {r['episodes']} | {_f3(r['reachability_bound'])} | "
                     f"{_ci3(r['reachability_bound_ci95'])} | {_f3(r['episodes_with_unreachable_insect'])} |")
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

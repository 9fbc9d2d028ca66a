"""Evaluate an agent on an AmphibianHunt env: the episode loop and its row (`evaluate_agent`).

An episode's capture rate is caught / spawned insects; a row averages it over episodes with a 95% bootstrap
interval. Each agent plays the first episode of N envs seeded seed, seed+1, ... on the native vector env, so
every agent meets the same insects, and a given seed gives the same report; an env whose episode ended is not
stepped again. Each row also carries the reachability bound of those episodes (`envs.world.ceiling`: the
fraction of their insects any agent could catch) and its normalized capture rate, capture rate / bound, with
a paired bootstrap interval. The agents it plays are `pipeline.agent_specs`', the bounds `pipeline.bounds`',
the reports of its rows `pipeline.report`'s.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import envs  # noqa: F401
from agents.errors import ConfigError
from envs.world.ceiling import BoundRefused

from .agent_specs import AgentSpec, make_agent
from .bounds import bound_refusal, episode_bounds, episode_value_bounds
from .stats import capture_rate, mean, normalized_capture_rate_ci, stratified_bootstrap_ci


def bootstrap_ci(x: np.ndarray, seed: int, n: int = 10_000) -> list[float]:
    """95% percentile bootstrap interval of the mean over episodes (pipeline.stats, one task)."""
    return list(stratified_bootstrap_ci([x], mean, reps=n, seed=seed)[1:])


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
        # no autoreset: an env whose episode ended is not stepped again (only its first episode counts)
        env = gym.make_vec(env_id, num_envs=episodes, vectorization_mode="vector_entry_point",
                           autoreset_mode=AutoresetMode.DISABLED, **kwargs)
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

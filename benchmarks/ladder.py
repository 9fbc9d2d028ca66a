"""The assumption ladder's table: each ladder tier at severities 0, 0.5 and 1, its reachability bound and the
servo, the oracle and random, on held-out episodes (docs/env.md, "Ladder results").

Each agent plays the first episode of N native vector envs seeded seed, seed+1, ... (like `evaluate.py`: the
same episodes for every agent). The bound (`envs.world.ceiling`) flies each episode's insects on that episode's
own flight draws (`HuntBatch.flight_noise`), so it holds on erratic flight too. Prints one markdown row per tier,
severity and agent: capture rate with its 95 % bootstrap interval, the bound, the normalized capture rate
(capture rate / bound, paired 95 % interval), the success rate, and the same for the value caught (the
forage tier's prey kinds; equal to the capture figures where every insect is worth 1).

Run: .venv/bin/python benchmarks/ladder.py [--episodes 100] [--seed 10000] [--tiers erratic]
[--severities 0,0.5,1] [--agents servo,oracle,random] (``classical``: each tier's strongest classical hunter,
`pipeline.evaluation.BEST_CLASSICAL`)
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers the ids)
from envs.hunt.scenarios import LADDER, SCENARIOS
from pipeline.evaluation import (
    BEST_CLASSICAL,
    TIER_OF,
    bootstrap_ci,
    episode_bounds,
    episode_value_bounds,
    make_agent,
    parse_agents,
)
from pipeline.stats import capture_rate, normalized_capture_rate_ci


def play(agent_name: str, env_id: str, severity: float, episodes: int, seed: int, **overrides) -> dict:
    steps = gym.spec(env_id).max_episode_steps
    vec = gym.make_vec(env_id, num_envs=episodes, vectorization_mode="vector_entry_point", severity=severity,
                       **overrides)
    if agent_name == "classical":  # the tier's strongest classical hunter (chosen on training seeds)
        agent_name = BEST_CLASSICAL[TIER_OF[env_id]]
    (spec,) = parse_agents(agent_name)  # servo:ORDER+TRACKER+DELAY+SEARCH+TRIANGULATION, oracle:ORDER
    agent = make_agent(spec, vec, seed, env_id)
    obs, _ = vec.reset(seed=seed)
    try:
        counts, values = episode_bounds(vec, env_id), episode_value_bounds(vec, env_id)
    except ValueError as exc:  # outside the bound's model (insects faster than its body): no bound
        print(f"<!-- no bound: {exc} -->")
        counts, values = np.full((episodes, 3), np.nan), np.full((episodes, 2), np.nan)
    bound = counts[:, 1] / np.maximum(counts[:, 0], 1)
    value_bound = values[:, 1] / np.maximum(values[:, 0], 1e-12)
    rate, success, first = np.zeros(episodes), np.zeros(episodes, bool), np.full(episodes, np.nan)
    value_rate, debris = np.zeros(episodes), np.zeros(episodes)
    done, start = np.zeros(episodes, bool), np.ones(episodes, bool)
    for _ in range(steps + 1):
        action, _ = agent.predict(obs, episode_start=start)
        obs, _, term, trunc, info = vec.step(action)
        start = term | trunc
        ended = start & ~done
        rate[ended] = capture_rate(info["captures"][ended], info["insects_spawned"][ended])
        success[ended] = info["is_success"][ended]
        value_rate[ended] = info["value_caught"][ended] / np.maximum(info["value_spawned"][ended], 1e-12)
        debris[ended] = info["debris_taken"][ended]
        fc = info["first_capture_step"][ended]
        first[ended] = np.where(fc >= 0, fc * vec.unwrapped.config.control_dt, np.nan)
        done |= ended
        if done.all():
            break
    norm = normalized_capture_rate_ci(rate, bound, reps=10_000, seed=seed)
    vnorm = normalized_capture_rate_ci(value_rate, value_bound, reps=10_000, seed=seed)
    return {"rate": rate.mean(), "ci": bootstrap_ci(rate, seed), "bound": bound.mean(), "norm": norm,
            "value_rate": value_rate.mean(), "value_ci": bootstrap_ci(value_rate, seed),
            "value_bound": value_bound.mean(), "value_norm": vnorm,
            "success": success.mean(), "debris": debris.mean(), "unreachable": (counts[:, 2] < counts[:, 0]).mean(),
            "first": float(np.nanmean(first)) if np.isfinite(first).any() else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=10000)
    ap.add_argument("--tiers", default=",".join(LADDER))
    ap.add_argument("--severities", default="0,0.5,1")
    ap.add_argument("--agents", default="servo,oracle,random")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="NAME=VALUE", help="overrides (exploration)")
    args = ap.parse_args()
    from pipeline.hyperparams import parse_pairs

    overrides = parse_pairs(args.env_kwargs, "--env-kwargs", "name")
    print(f"{args.episodes} episodes, seeds {args.seed}-{args.seed + args.episodes - 1}, overrides {overrides}")
    print("| tier | severity | agent | capture rate | 95% CI | bound | normalized | 95% CI | success | 1st catch (s) | "
          "value rate | 95% CI | value bound | normalized value | 95% CI | specks taken |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for tier in args.tiers.split(","):
        env_id = SCENARIOS[tier]["id"]
        for severity in (float(s) for s in args.severities.split(",")):
            for name in args.agents.split(","):
                t = time.perf_counter()
                r = play(name, env_id, severity, args.episodes, args.seed, **overrides)
                (lo, hi), (n, n_lo, n_hi) = r["ci"], r["norm"]
                (vlo, vhi), (vn, vn_lo, vn_hi) = r["value_ci"], r["value_norm"]
                took = time.perf_counter() - t
                shown = f"classical: {BEST_CLASSICAL[tier]}" if name == "classical" else name
                print(f"| {tier} | {severity:g} | {shown} | {r['rate']:.3f} | [{lo:.3f}, {hi:.3f}] | "
                      f"{r['bound']:.3f} | {n:.3f} | [{n_lo:.3f}, {n_hi:.3f}] | {r['success']:.2f} | "
                      f"{'-' if r['first'] is None else format(r['first'], '.2f')} | {r['value_rate']:.3f} | "
                      f"[{vlo:.3f}, {vhi:.3f}] | {r['value_bound']:.3f} | {vn:.3f} | [{vn_lo:.3f}, {vn_hi:.3f}] | "
                      f"{r['debris']:.2f} | <!-- {took:.0f} s -->", flush=True)


if __name__ == "__main__":
    main()

"""Evaluate the visual-servo hunter: capture rate (95% bootstrap CI), success rate, time to first capture.

`python -m agents.evaluate_servo --episodes 200 --seed 20000 [--tier easy,standard,hard]`: the first
episode of each of N envs seeded seed, seed+1, ... (seeds no test or tuning uses), on the native vector env.
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium as gym
import numpy as np

import envs  # noqa: F401
from envs.hunt import SCENARIOS

from .servo import VisualServoAgent


def bootstrap_ci(x: np.ndarray, rng: np.random.Generator, n: int = 10_000) -> tuple[float, float]:
    means = rng.choice(x, size=(n, len(x)), replace=True).mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def evaluate(tier: str, episodes: int, seed: int) -> dict:
    spec = SCENARIOS[tier]
    env = gym.make_vec(spec["id"], num_envs=episodes, vectorization_mode="vector_entry_point")
    agent = VisualServoAgent.from_env(env)
    obs, _ = env.reset(seed=seed)
    done = np.zeros(episodes, dtype=bool)
    rate = np.zeros(episodes)
    success = np.zeros(episodes, dtype=bool)
    first = np.full(episodes, np.nan)
    start = np.ones(episodes, dtype=bool)
    t0 = time.perf_counter()
    for _ in range(spec["max_episode_steps"]):
        action, _ = agent.predict(obs, episode_start=start)
        obs, _, term, trunc, info = env.step(action)
        start = term | trunc
        ended = start & ~done
        rate[ended] = info["captures"][ended] / info["insects_spawned"][ended]
        success[ended] = info["is_success"][ended]
        fc = info["first_capture_step"]
        first[ended] = np.where(fc[ended] >= 0, fc[ended] * env.config.control_dt, np.nan)
        done |= ended
        if done.all():
            break
    ci = bootstrap_ci(rate, np.random.default_rng(seed))
    return {"tier": tier, "episodes": episodes, "capture_rate": float(rate.mean()), "capture_rate_ci95": ci,
            "success_rate": float(success.mean()), "mean_time_to_first_capture_s": float(np.nanmean(first)),
            "no_capture_episodes": int(np.isnan(first).sum()), "wall_s": time.perf_counter() - t0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=20000)
    ap.add_argument("--tier", default="easy,standard,hard")
    args = ap.parse_args(argv)
    tiers = args.tier.split(",")
    bad = [t for t in tiers if t not in SCENARIOS]
    if bad or args.episodes < 1:
        print(f"evaluate_servo: error: unknown tier {bad[0]!r}" if bad else "evaluate_servo: error: --episodes "
              "must be >= 1", file=sys.stderr)
        return 2
    print(f"{'tier':9s} {'episodes':>8s} {'capture rate':>13s} {'95% CI':>17s} {'success':>8s} {'t first (s)':>11s}")
    for tier in tiers:
        r = evaluate(tier, args.episodes, args.seed)
        lo, hi = r["capture_rate_ci95"]
        print(f"{tier:9s} {r['episodes']:8d} {r['capture_rate']:13.3f} [{lo:6.3f}, {hi:6.3f}] "
              f"{r['success_rate']:8.3f} {r['mean_time_to_first_capture_s']:11.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

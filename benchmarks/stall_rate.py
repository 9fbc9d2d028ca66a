"""How often v2's stall rule fires: control periods whose ROS34PW2 steps crawl and RK4 finishes.

Every v2 id, each tier's best classical hunter and uniform random torques, ``--episodes`` held-out episodes
from seed 10000 on the native vector env, each env to its episode's end: the env's own counters
(`state["physics"]`: integrator steps, forward-dynamics evaluations, fallbacks) summed over the episodes.
A fallback is an interval of 2,000 ROS34PW2 steps cut to 1e-9 s, then v1's RK4 steps of 0.5 ms: converged
(tests/test_stall_fallback.py) but about 11,000 evaluations, where a whole env step takes 11-50.

Run: `.venv/bin/python benchmarks/stall_rate.py` (about 4 minutes on 2 cores); writes results/stall_rate.json.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers the ids)
from envs.hunt.introspect import hunt_batch
from envs.hunt.scenarios import SCENARIOS, env_id
from pipeline.agent_specs import BEST_CLASSICAL, make_agent, parse_agents
from pipeline.atomic import write_text_atomic

ROOT = Path(__file__).resolve().parents[1]


def stall_counts(tier: str, agent: str, episodes: int, seed: int = 10000) -> dict:
    """The fallbacks, steps and evaluations of ``episodes`` episodes of the tier's v2 id played by ``agent``
    (a name `parse_agents` reads, or "random")."""
    id_ = env_id(tier, 2)
    env = gym.make_vec(id_, num_envs=episodes, vectorization_mode="vector_entry_point")
    S = hunt_batch(env)[1].S
    (spec,) = parse_agents(agent)
    policy = make_agent(spec, env, seed, id_)
    obs, _ = env.reset(seed=seed)
    start = np.ones(episodes, bool)
    done = np.zeros(episodes, bool)
    totals = np.zeros((episodes, 3))  # fallbacks, integrator steps, evaluations, each at its episode's end
    env_steps = np.zeros(episodes)
    t0 = time.perf_counter()
    for _ in range(gym.spec(id_).max_episode_steps + 1):
        action, _ = policy.predict(obs, episode_start=start)
        obs, _, term, trunc, _ = env.step(action)
        ended = (term | trunc) & ~done
        live = ~done
        env_steps += live
        now = np.stack([S["physics"][k] for k in ("fallbacks", "steps", "evaluations")], axis=1)
        totals[live] = now[live]  # (an ended env's counters are its episode's: the reset comes next step)
        done |= ended
        start = term | trunc
        if done.all():
            break
    env.close()
    fallbacks = totals[:, 0]
    return {"tier": tier, "env": id_, "agent": agent, "episodes": episodes, "env_steps": int(env_steps.sum()),
            "fallbacks": int(fallbacks.sum()), "episodes_with_a_fallback": int((fallbacks > 0).sum()),
            "fallbacks_per_1000_env_steps": round(float(1000 * fallbacks.sum() / env_steps.sum()), 3),
            "evaluations_per_env_step": round(float(totals[:, 2].sum() / env_steps.sum()), 1),
            "integrator_steps_per_env_step": round(float(totals[:, 1].sum() / env_steps.sum()), 2),
            "seconds": round(time.perf_counter() - t0, 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=64)
    ap.add_argument("--out", default=str(ROOT / "results" / "stall_rate.json"))
    args = ap.parse_args(argv)
    rows = []
    for tier in SCENARIOS:
        for agent in (BEST_CLASSICAL.get(tier, "servo"), "random"):
            rows.append(stall_counts(tier, agent, args.episodes))
            r = rows[-1]
            print(f"{tier:9s} {agent:34s} {r['fallbacks']:4d} fallbacks in {r['episodes_with_a_fallback']:3d} of "
                  f"{r['episodes']} episodes ({r['fallbacks_per_1000_env_steps']:.3f} per 1000 env steps), "
                  f"{r['evaluations_per_env_step']:.1f} evaluations per env step, {r['seconds']:.0f} s", flush=True)
    report = {"date": time.strftime("%Y-%m-%d"), "episodes": args.episodes, "seed": 10000, "rows": rows}
    write_text_atomic(args.out, json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Soak: the native vector env held under load, every value checked.

For each tier (the three base tiers and three ladder tiers at severity 1) and each policy (uniform random
and bang-bang torques), a `HuntingVectorEnv` of 1024 envs at the latest version steps ``--steps`` env steps
in all (default 10^7 each), resetting at the tier's time limit, after an uncounted warm-up of one whole
episode and its reset: every observation, reward and physics value (q, qd, the insects' positions and
velocities) is checked finite at every counted step; the resident memory is read after the first counted
tenth and at the end; steps/s is timed over the first tenth (less its first step) and the last tenth.
Writes results/soak.json (or ``--out``).

Run: `.venv/bin/python benchmarks/soak.py` (10^7 steps per case, 12 cases: about an hour on 2 cores);
the short form in `make test` (tests/test_soak.py) soaks 10^5 steps of 64 envs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from datetime import date
from pathlib import Path

import numba
import numpy as np

from envs.hunt import HuntingVectorEnv
from envs.hunt.layout import N_DOF
from envs.hunt.scenarios import LATEST_VERSION, SCENARIOS, VERSIONS

ROOT = Path(__file__).resolve().parents[1]
TIERS = ("easy", "standard", "hard", "leaves", "current", "debris")
POLICIES = ("random", "bang")
N_ENVS = 1024


def rss_bytes() -> int:
    """This process's resident memory now (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def soak(tier: str, policy: str, steps: int, n_envs: int = N_ENVS, seed: int = 0) -> dict:
    """One case's figures (module doc); raises AssertionError at the first non-finite value."""
    limit = SCENARIOS[tier]["max_episode_steps"]
    env = HuntingVectorEnv(n_envs, scenario=tier, max_episode_steps=limit, **VERSIONS[LATEST_VERSION])
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    # warm-up, not counted: one whole episode and its reset, so every kernel path is compiled and every
    # buffer the autoreset needs exists (their memory is not growth)
    for _ in range(limit + 2):
        env.step(rng.uniform(-1, 1, (n_envs, N_DOF)))
    batches = max(10, -(-steps // n_envs))
    tenth = max(1, batches // 10)
    times = np.zeros(batches)
    warm_rss = None
    episodes = 0
    for i in range(batches):
        a = rng.uniform(-1, 1, (n_envs, N_DOF))
        if policy == "bang":
            a = np.sign(a)
        t = time.perf_counter()
        obs, reward, terminated, truncated, _ = env.step(a)
        times[i] = time.perf_counter() - t
        S = env._batch.S
        finite = (np.isfinite(obs).all() and np.isfinite(reward).all() and np.isfinite(S["q"]).all()
                  and np.isfinite(S["qd"]).all() and np.isfinite(S["pos"]).all() and np.isfinite(S["vel"]).all())
        assert finite, f"{tier}/{policy}: a non-finite value at batch step {i}"
        episodes += int(np.sum(terminated | truncated))
        if i == tenth - 1:
            warm_rss = rss_bytes()
    end_rss = rss_bytes()
    first = times[1:tenth + 1].sum() if tenth > 1 else times[1]
    first_steps = n_envs * (tenth if tenth > 1 else 1)
    last = times[-tenth:].sum()
    return {"tier": tier, "policy": policy, "env_steps": batches * n_envs, "episodes": episodes,
            "rss_after_warmup_mb": warm_rss / 2**20, "rss_end_mb": end_rss / 2**20,
            "rss_growth": (end_rss - warm_rss) / warm_rss, "steps_per_s_first_tenth": first_steps / first,
            "steps_per_s_last_tenth": tenth * n_envs / last, "finite": True}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10**7, help="env steps per case (default 10^7)")
    ap.add_argument("--tiers", default=",".join(TIERS))
    ap.add_argument("--envs", type=int, default=N_ENVS, help="envs in the vector env (default 1024)")
    ap.add_argument("--out", default=str(ROOT / "results" / "soak.json"))
    args = ap.parse_args(argv)
    cases = []
    print(f"{'tier':9s} {'policy':7s} {'env steps':>11s} {'episodes':>9s} {'RSS MB':>8s} {'growth':>8s} "
          f"{'first k/s':>9s} {'last k/s':>9s}")
    for tier in args.tiers.split(","):
        for policy in POLICIES:
            c = soak(tier, policy, args.steps, args.envs)
            cases.append(c)
            print(f"{tier:9s} {policy:7s} {c['env_steps']:11,d} {c['episodes']:9,d} {c['rss_end_mb']:8.1f} "
                  f"{100 * c['rss_growth']:7.2f}% {c['steps_per_s_first_tenth'] / 1e3:9.1f} "
                  f"{c['steps_per_s_last_tenth'] / 1e3:9.1f}", flush=True)
    result = {"date": date.today().isoformat(), "machine": f"{platform.machine()}, {numba.config.NUMBA_NUM_THREADS} "
              f"cores", "version": LATEST_VERSION, "n_envs": args.envs, "cases": cases}
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

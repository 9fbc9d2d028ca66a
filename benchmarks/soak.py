"""Soak: the native vector env held under load, every value checked.

For each tier (the three base tiers and three ladder tiers at severity 1) and each policy (uniform random and
bang-bang torques), a `HuntingVectorEnv` of 1024 envs at the latest version steps ``--steps`` env steps in all
(default 10^7 each), resetting at the tier's time limit, after an uncounted warm-up (`warm_up`): every
observation, reward and physics value (q, qd, the insects' positions and velocities) is checked finite at
every counted step; the resident memory is read at the end of every counted tenth, and its growth is the last
reading over the first. Speed is timed per tenth of the counted steps as CPU time per env step (this process's
CPU time, all threads: what another job on the machine, or a pause, does not change) and as wall steps/s; the
case is *steady* when its last tenth costs no more CPU per step than 1.1 x the dearest of the first nine (a
leak or a growing table would make the last tenth the dearest of all, and by more than noise). Writes
results/soak.json (or ``--out``) after every case; ``--resume`` keeps the cases already there that were run at
the same steps, envs, version and `PROTOCOL`, so a long soak can be finished in parts.

Run: `.venv/bin/python benchmarks/soak.py` (10^7 steps per case, 12 cases: about 3 hours on 2 cores);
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
STEADY_MARGIN = 1.1  # the last tenth may cost up to this times the dearest earlier tenth's CPU per step
# 2: RSS read at every tenth; 3: on the kernel that steps a subset of the envs in place (before, the vector
# env copied the subset's 8 MB of records out and back, and the allocator kept one such copy for good:
# standard +3.8 %, once, in protocol 2). --resume runs the cases of another protocol again
PROTOCOL = 3


def rss_bytes() -> int:
    """This process's resident memory now (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def batches_of(steps: int, n_envs: int) -> int:
    """Vector steps a case takes: ``steps`` env steps rounded up to whole batches, at least ten (one a tenth)."""
    return max(10, -(-steps // n_envs))


def warm_up(env: HuntingVectorEnv, limit: int, rng: np.random.Generator) -> None:
    """Run, uncounted, one whole episode of ``env`` and its reset, so that every kernel path is compiled (or
    loaded from the cache) and every buffer the autoreset needs exists: what each costs once is not growth."""
    for _ in range(limit + 2):
        env.step(rng.uniform(-1, 1, (env.num_envs, N_DOF)))


def soak(tier: str, policy: str, steps: int, n_envs: int = N_ENVS, seed: int = 0) -> dict:
    """One case's figures (module doc); raises AssertionError at the first non-finite value."""
    limit = SCENARIOS[tier]["max_episode_steps"]
    env = HuntingVectorEnv(n_envs, scenario=tier, max_episode_steps=limit, **VERSIONS[LATEST_VERSION])
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    warm_up(env, limit, rng)
    batches = batches_of(steps, n_envs)
    tenth = max(1, batches // 10)
    wall = np.zeros(batches)
    cpu = np.zeros(batches)
    rss = []  # at the end of each tenth
    episodes = 0
    for i in range(batches):
        a = rng.uniform(-1, 1, (n_envs, N_DOF))
        if policy == "bang":
            a = np.sign(a)
        t, c = time.perf_counter(), time.process_time()
        obs, reward, terminated, truncated, _ = env.step(a)
        cpu[i] = time.process_time() - c
        wall[i] = time.perf_counter() - t
        S = env._batch.S
        finite = (np.isfinite(obs).all() and np.isfinite(reward).all() and np.isfinite(S["q"]).all()
                  and np.isfinite(S["qd"]).all() and np.isfinite(S["pos"]).all() and np.isfinite(S["vel"]).all())
        assert finite, f"{tier}/{policy}: a non-finite value at batch step {i}"
        episodes += int(np.sum(terminated | truncated))
        if (i + 1) % tenth == 0 and len(rss) < 9:
            rss.append(rss_bytes())
    rss.append(rss_bytes())
    # ten tenths (the last takes the remainder); the first counted step is dropped from the first tenth
    bounds = [1] + [k * tenth for k in range(1, 10)] + [batches]
    cpu_us = [1e6 * cpu[a:b].sum() / ((b - a) * n_envs) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    wall_rate = [(b - a) * n_envs / wall[a:b].sum() for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    return {"tier": tier, "policy": policy, "env_steps": batches * n_envs, "n_envs": n_envs,
            "version": LATEST_VERSION, "protocol": PROTOCOL, "episodes": episodes,
            "rss_after_warmup_mb": rss[0] / 2**20, "rss_end_mb": rss[-1] / 2**20,
            "rss_growth": (rss[-1] - rss[0]) / rss[0], "rss_mb_by_tenth": [r / 2**20 for r in rss],
            "cpu_us_per_step_by_tenth": cpu_us, "steps_per_s_by_tenth": wall_rate,
            "steps_per_s_first_tenth": wall_rate[0], "steps_per_s_last_tenth": wall_rate[-1],
            "steady": bool(cpu_us[-1] <= STEADY_MARGIN * max(cpu_us[:-1])),
            "wall_s": float(wall.sum()), "finite": True}

def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10**7, help="env steps per case (default 10^7)")
    ap.add_argument("--tiers", default=",".join(TIERS))
    ap.add_argument("--envs", type=int, default=N_ENVS, help="envs in the vector env (default 1024)")
    ap.add_argument("--out", default=str(ROOT / "results" / "soak.json"))
    ap.add_argument("--resume", action="store_true", help="keep the cases already in --out run at these "
                    "steps, envs, version and protocol, and run only the others")
    args = ap.parse_args(argv)
    for name in ("steps", "envs"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} must be >= 1")
    out = Path(args.out)
    kept = {}
    if args.resume and out.exists():
        for c in json.loads(out.read_text())["cases"]:
            if (c.get("version") == LATEST_VERSION and c.get("protocol") == PROTOCOL and c.get("n_envs") == args.envs
                    and c["env_steps"] == batches_of(args.steps, args.envs) * args.envs):
                kept[c["tier"], c["policy"]] = c
    cases = []
    print(f"{'tier':9s} {'policy':7s} {'env steps':>11s} {'episodes':>9s} {'RSS MB':>8s} {'growth':>8s} "
          f"{'CPU us/step first':>17s} {'last':>6s} {'steady':>6s}")
    for tier in args.tiers.split(","):
        for policy in POLICIES:
            c = kept.get((tier, policy)) or soak(tier, policy, args.steps, args.envs)
            cases.append(c)
            us = c["cpu_us_per_step_by_tenth"]
            print(f"{tier:9s} {policy:7s} {c['env_steps']:11,d} {c['episodes']:9,d} {c['rss_end_mb']:8.1f} "
                  f"{100 * c['rss_growth']:7.2f}% {us[0]:17.1f} {us[-1]:6.1f} {str(c['steady']):>6s}", flush=True)
            result = {"date": date.today().isoformat(), "machine": f"{platform.machine()}, "
                      f"{numba.config.NUMBA_NUM_THREADS} cores", "version": LATEST_VERSION, "n_envs": args.envs,
                      "steps_per_case": args.steps, "cases": cases}
            out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Evaluate the visual-servo hunter per tier: capture rate (95% bootstrap CI), success, time to first capture.

`python -m pipeline.evaluate_servo --episodes 200 --seed 20000 [--tier easy,standard,hard] [--agent oracle]`:
the first episode of each of N envs seeded seed, seed+1, ... (seeds no test or tuning uses). A shortcut for
`evaluate.py --agents servo` that prints one line per tier, with the episodes' reachability bound and the
capture rate normalized by it; ``--agent oracle`` runs the privileged oracle on the servo's controller instead.
"""

from __future__ import annotations

import argparse
import sys

from envs.hunt import SCENARIOS

from .agent_specs import AgentSpec
from .evaluation import evaluate_agent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=20000)
    ap.add_argument("--tier", default="easy,standard,hard")
    ap.add_argument("--agent", default="servo", choices=("servo", "oracle"))
    args = ap.parse_args(argv)
    tiers = args.tier.split(",")
    bad = [t for t in tiers if t not in SCENARIOS]
    if bad or args.episodes < 1:
        print(f"evaluate_servo: error: unknown tier {bad[0]!r}" if bad else "evaluate_servo: error: --episodes "
              "must be >= 1", file=sys.stderr)
        return 2
    print(f"{'tier':9s} {'episodes':>8s} {'capture rate':>13s} {'95% CI':>17s} {'success':>8s} {'t first (s)':>11s} "
          f"{'bound':>6s} {'normalized':>10s}")
    for tier in tiers:
        r = evaluate_agent(AgentSpec(args.agent, args.agent), SCENARIOS[tier]["id"], args.episodes, args.seed)
        lo, hi = r["capture_rate_ci95"]
        t = r["mean_time_to_first_capture_s"]
        print(f"{tier:9s} {r['episodes']:8d} {r['capture_rate']:13.3f} [{lo:6.3f}, {hi:6.3f}] "
              f"{r['success_rate']:8.3f} {'-' if t is None else f'{t:11.2f}'} {r['reachability_bound']:6.3f} "
              f"{r['normalized_capture_rate']:10.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

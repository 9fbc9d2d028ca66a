"""Evaluate agents on AmphibianHunt envs and write a report.

    python evaluate.py --agents servo,random,ppo=PATH,sac=PATH --env ID[,ID...] --episodes 200 --seed 10000
                       --out reports/NAME [--video]

Writes ``report.json`` ({"results": [one row per agent and env], ...}), ``report.md`` (tables and plots),
PNG plots (capture rate with 95% intervals, time-to-capture distributions, learning curves from the runs'
TensorBoard logs) and, with ``--video``, a GIF of one episode per agent. Deterministic for a given seed.
A model's VecNormalize statistics and config are found from its path. Bad input: one line, exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def main(argv: list[str] | None = None) -> int:
    ap = _Parser(prog="evaluate.py", description=__doc__.splitlines()[0])
    ap.add_argument("--agents", default="servo,random")
    ap.add_argument("--env", default="AmphibianHunt-v0")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=10000)
    ap.add_argument("--out", default="reports/latest")
    ap.add_argument("--video", action="store_true")
    args = ap.parse_args(argv)
    from agents.evaluation import ENV_IDS, evaluate_agent, headline_table, parse_agents, write_report, write_video
    from agents.rl import ConfigError

    try:
        specs = parse_agents(args.agents)
        env_ids = [e.strip() for e in args.env.split(",") if e.strip()]
        bad = [e for e in env_ids if e not in ENV_IDS]
        if bad or not env_ids:
            raise ConfigError(f"unknown env id {bad[0] if bad else ''!r}; choose from {sorted(ENV_IDS)}")
        if args.episodes < 1:
            raise ConfigError(f"--episodes must be >= 1, got {args.episodes}")
        out = Path(args.out)
        rows = [evaluate_agent(s, e, args.episodes, args.seed) for e in env_ids for s in specs]
        out.mkdir(parents=True, exist_ok=True)
        videos = [write_video(s, env_ids[0], args.seed, out) for s in specs] if args.video else []
        write_report(rows, specs, out, args.seed, args.episodes, videos)
    except ConfigError as exc:
        print(f"evaluate.py: error: {exc}", file=sys.stderr)
        return 2
    print(headline_table(rows))
    print(f"report: {out / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

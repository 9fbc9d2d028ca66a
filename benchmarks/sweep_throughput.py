"""Training throughput of a finished sweep against one plain run, from their attempt logs (attempts.jsonl).

    python benchmarks/sweep_throughput.py runs/sweeps/ppo-quick --reference runs/ppo-1m

Per trial: env steps / (done - first start) seconds; the sweep: all trials' steps / (last done - first
start), i.e. what running trials side by side on Ray buys over one `train.py` run using every core (the
reference, e.g. `python train.py --algo ppo --env AmphibianHunt-v0 --timesteps 1000000 --run-dir runs/ppo-1m`).
Run both on the same, otherwise idle machine.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.training import read_events  # noqa: E402


def span(run_dir: Path) -> tuple[float, float, int]:
    """(first start, last done, steps) of a finished run."""
    events = read_events(run_dir)
    starts = [e["time"] for e in events if e["event"] == "start"]
    dones = [e for e in events if e["event"] == "done"]
    if not starts or not dones:
        raise SystemExit(f"sweep_throughput.py: error: {run_dir} has no finished attempt in attempts.jsonl")
    return min(starts), dones[-1]["time"], int(dones[-1]["timesteps"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("--reference", help="a plain train.py run dir to compare with")
    args = ap.parse_args()
    trials = sorted(p.parent for p in Path(args.sweep_dir).glob("trials/*/attempts.jsonl"))
    if not trials:
        raise SystemExit(f"sweep_throughput.py: error: no trials with attempt logs under {args.sweep_dir}")
    spans = [span(t) for t in trials]
    print(f"{'trial':40s} {'seconds':>8s} {'steps':>9s} {'steps/s':>8s}")
    for t, (a, b, n) in zip(trials, spans, strict=True):
        print(f"{t.name:40s} {b - a:8.0f} {n:9d} {n / (b - a):8.0f}")
    wall = max(b for _, b, _ in spans) - min(a for a, _, _ in spans)
    total = sum(n for _, _, n in spans)
    print(f"sweep: {len(trials)} trials, {total} steps in {wall:.0f} s = {total / wall:.0f} steps/s")
    if args.reference:
        a, b, n = span(Path(args.reference))
        print(f"reference {args.reference}: {n} steps in {b - a:.0f} s = {n / (b - a):.0f} steps/s")
        print(f"ratio sweep / reference: {(total / wall) / (n / (b - a)):.2f}")


if __name__ == "__main__":
    main()

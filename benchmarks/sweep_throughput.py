"""Training throughput of a finished sweep against one plain run, from their attempt logs (attempts.jsonl).

    python benchmarks/sweep_throughput.py runs/sweeps/ppo-quick --reference runs/ppo-1m

Per trial: env steps / seconds spent in its attempts; the sweep: all trials' steps / (last done - first
start) wall-clock, i.e. what running trials side by side on Ray buys over one `train.py` run using every core (the
reference, e.g. `python train.py --algo ppo --env AmphibianHunt-v1 --timesteps 1000000 --run-dir runs/ppo-1m`).
Run both on the same, otherwise idle machine.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.training import read_events  # noqa: E402


def span(run_dir: Path) -> tuple[float, float, float, int]:
    """(first start, last done, seconds spent in attempts, steps) of a finished run.

    An attempt lasts from its start line to its end line; a lost attempt (no end line) until the next start,
    an upper bound. Idle time between attempts (after a Ctrl-C, say) is not counted.
    """
    events = read_events(run_dir)
    dones = [e for e in events if e["event"] == "done"]
    starts = [i for i, e in enumerate(events) if e["event"] == "start"]
    if not starts or not dones:
        raise SystemExit(f"sweep_throughput.py: error: {run_dir} has no finished attempt in attempts.jsonl")
    busy = 0.0
    for i in starts:
        end = next((e for e in events[i + 1:] if e["event"] != "start"), None)
        nxt = next((e for e in events[i + 1:] if e["event"] == "start"), None)
        stop = end if end is not None and (nxt is None or end["time"] <= nxt["time"]) else nxt
        busy += (stop["time"] - events[i]["time"]) if stop is not None else 0.0
    return events[starts[0]]["time"], dones[-1]["time"], busy, int(dones[-1]["timesteps"])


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
    for t, (_, _, busy, n) in zip(trials, spans, strict=True):
        print(f"{t.name:40s} {busy:8.0f} {n:9d} {n / busy:8.0f}")
    wall = max(s[1] for s in spans) - min(s[0] for s in spans)
    total = sum(s[3] for s in spans)
    print(f"sweep: {len(trials)} trials, {total} steps in {wall:.0f} s wall-clock = {total / wall:.0f} steps/s")
    if args.reference:
        _, _, busy, n = span(Path(args.reference))
        print(f"reference {args.reference}: {n} steps in {busy:.0f} s = {n / busy:.0f} steps/s")
        print(f"ratio sweep / reference: {(total / wall) / (n / busy):.2f}")


if __name__ == "__main__":
    main()

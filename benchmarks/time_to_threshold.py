"""Samples and minutes to a capture-rate threshold: every checkpoint of a run on held-out episodes.

    python benchmarks/time_to_threshold.py runs/ppo-standard [runs/sac-standard ...] [--episodes 200]
        [--seed 10000] [--threshold 0.98] [--out reports/time-to-threshold.json]

Each checkpoint (``checkpoints/rl_model_<steps>_steps.zip`` with its VecNormalize statistics) is evaluated
deterministically on the same held-out episodes as `evaluate.py` (seeds ``seed .. seed + episodes - 1``);
its wall-clock time is the checkpoint file's modification time minus the start of the run that wrote it: the
last fresh (not resumed) ``start`` in ``attempts.jsonl`` before it, so it includes the run's startup, its
evaluations, its checkpoints and any resumed attempts, but not an earlier run in the same dir. Prints one line
per checkpoint and, per run, the first checkpoint at or above the threshold; writes the table as JSON.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.agent_specs import AgentSpec
from pipeline.evaluation import evaluate_agent  # noqa: E402
from pipeline.train_callbacks import checkpoint_paths  # noqa: E402
from pipeline.training import read_events  # noqa: E402


def checkpoints(run: Path) -> list[tuple[int, Path]]:
    found = []
    for path in (run / "checkpoints").glob("rl_model_*_steps.zip"):
        m = re.fullmatch(r"rl_model_(\d+)_steps", path.stem)
        if m:
            found.append((int(m.group(1)), path))
    return sorted(found)


def curve(run: Path, episodes: int, seed: int) -> list[dict]:
    import yaml

    cfg = yaml.safe_load((run / "config.yaml").read_text())
    starts = sorted(e["time"] for e in read_events(run) if e["event"] == "start" and not e.get("resumed_from"))
    if not starts:
        raise SystemExit(f"time_to_threshold.py: {run} has no attempts.jsonl start")

    def started(mtime: float) -> float:
        return max([t for t in starts if t <= mtime], default=starts[0])

    rows = []
    for steps, ckpt in checkpoints(run):
        stats, _ = checkpoint_paths(ckpt)
        with tempfile.TemporaryDirectory() as tmp:  # a model dir as evaluate.py reads it
            shutil.copy(ckpt, Path(tmp) / "model.zip")
            if stats is not None:
                shutil.copy(stats, Path(tmp) / "vecnormalize.pkl")
            (Path(tmp) / "config.yaml").write_text(yaml.safe_dump(cfg))
            spec = AgentSpec(f"{cfg['algo']}:{steps}", cfg["algo"], Path(tmp) / "model.zip",
                             dict(cfg.get("env_kwargs") or {}))
            row = evaluate_agent(spec, cfg["env"], episodes, seed)
        rows.append({"run": str(run), "algo": cfg["algo"], "env": cfg["env"], "steps": steps,
                     "minutes": round((ckpt.stat().st_mtime - started(ckpt.stat().st_mtime)) / 60, 2),
                     "capture_rate": round(row["capture_rate"], 4),
                     "capture_rate_ci95": [round(x, 4) for x in row["capture_rate_ci95"]]})
        print(f"{run.name}: {steps:>9} steps {rows[-1]['minutes']:6.2f} min  capture rate "
              f"{row['capture_rate']:.3f} [{row['capture_rate_ci95'][0]:.3f}, {row['capture_rate_ci95'][1]:.3f}]",
              flush=True)
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=10000)
    ap.add_argument("--threshold", type=float, default=0.98)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    table = []
    for run in args.runs:
        rows = curve(run, args.episodes, args.seed)
        table += rows
        hit = next((r for r in rows if r["capture_rate"] >= args.threshold), None)
        print(f"{run.name}: " + (f"{args.threshold} reached at {hit['steps']} steps, {hit['minutes']} min"
                                 if hit else f"{args.threshold} not reached; best "
                                 f"{max((r['capture_rate'] for r in rows), default=0):.3f}"))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"threshold": args.threshold, "episodes": args.episodes,
                                        "seed": args.seed, "rows": table}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

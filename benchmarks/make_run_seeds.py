"""`make run` over several training seeds: its wall-clock, PPO's env steps/s and where the time goes
(`profile.json`), and the capture rate against the servo's on the same 200 held-out episodes.

    .venv/bin/python benchmarks/make_run_seeds.py            # seeds 0-4 -> results/make_run.json

Each seed runs the two commands `make run` runs, read from `make -n run` (so they cannot drift from the
Makefile), with ``--seed`` added to the training and its own run and report folders under
``runs/make-run-seeds/``. Run it on an otherwise idle machine: the wall-clock figures are the point. Each seed
starts once the 1-minute load has fallen to half the cores (as on a machine a user has just sat down at), and
its record keeps the load it started at and the threads train.py chose. The evaluations share one cache
(``RUNS/eval_cache``), emptied first: the first seed evaluates every row, as a fresh clone's first `make run`
does, and the later ones take the servo's, random's and the reference model's rows from it, as a user's
later `make run` does; each record counts the rows it evaluated.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import shutil
import subprocess
import sys
import time
from datetime import date
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from train import machine_busy  # noqa: E402  (the load rule train.py picks its threads by)

WITHIN = 0.02  # PPO's capture rate may trail the servo's by at most this (`make run`'s promise)


def make_run_commands(run_dir: Path, out: Path, cache: Path) -> tuple[list[str], list[str]]:
    """The training and evaluation commands of `make run`, with this run dir, report folder and evaluation
    cache."""
    text = subprocess.run(["make", "-n", "-s", "run", f"RUN_DIR={run_dir}"], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout
    joined = text.replace("\\\n", " ")
    train = next(shlex.split(line) for line in joined.splitlines() if " train.py " in line)
    evaluate = next(shlex.split(line) for line in joined.splitlines() if " evaluate.py " in line)
    evaluate[evaluate.index("--out") + 1] = str(out)
    return train, [*evaluate, "--eval-cache", str(cache)]


def settle(limit_s: float = 180.0) -> float:
    """Wait until the 1-minute load is at most half the cores, as on the idle machine a user's `make run` starts
    on (train.py picks numba's threading layer by it: OpenMP when idle), at most ``limit_s``; returns the load."""
    end = time.monotonic() + limit_s
    while machine_busy() and time.monotonic() < end:
        time.sleep(5)
    return os.getloadavg()[0]


def one_seed(seed: int, base: Path) -> dict:
    run_dir, out, cache = base / f"s{seed}", base / f"s{seed}-report", base / "eval_cache"
    train, evaluate = make_run_commands(run_dir, out, cache)
    load = settle()
    t0 = time.perf_counter()
    subprocess.run([*train, "--seed", str(seed), "--no-progress"], cwd=ROOT, check=True)
    t1 = time.perf_counter()
    cached = set(cache.glob("*.json"))
    subprocess.run([*evaluate, "--no-progress"], cwd=ROOT, check=True)
    t2 = time.perf_counter()
    rows = {r["agent"]: r for r in json.loads((out / "report.json").read_text())["results"]}
    ppo = next(r for name, r in rows.items() if name.startswith("ppo") and r.get("model") == str(run_dir / "model.zip"))
    servo = rows["servo"]
    profile = json.loads((run_dir / "profile.json").read_text())
    threads = (yaml.safe_load((run_dir / "config.yaml").read_text()) or {}).get("threads")
    return {"seed": seed, "load_at_start": round(load, 2), "threads": threads,
            "wall_s": t2 - t0, "train_wall_s": t1 - t0, "evaluate_wall_s": t2 - t1,
            "rows_evaluated": len(set(cache.glob("*.json")) - cached), "rows": len(rows),
            "profile": profile, "ppo_capture_rate": ppo["capture_rate"], "ppo_ci95": ppo["capture_rate_ci95"],
            "servo_capture_rate": servo["capture_rate"],
            "within": bool(ppo["capture_rate"] >= servo["capture_rate"] - WITHIN)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--runs", default=str(ROOT / "runs" / "make-run-seeds"))
    ap.add_argument("--out", default=str(ROOT / "results" / "make_run.json"))
    args = ap.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        ap.error(f"--seeds must be comma-separated integers, got {args.seeds!r}")
    shutil.rmtree(Path(args.runs) / "eval_cache", ignore_errors=True)  # the first seed: a fresh clone's
    cases = []
    for seed in seeds:
        c = one_seed(seed, Path(args.runs))
        cases.append(c)
        print(f"seed {seed}: make run {c['wall_s']:.0f} s (training {c['train_wall_s']:.0f} s, "
              f"{c['profile']['env_steps_per_s']:,.0f} env steps/s), PPO {c['ppo_capture_rate']:.3f} against the "
              f"servo's {c['servo_capture_rate']:.3f}", flush=True)
    result = {"date": date.today().isoformat(), "machine": f"{platform.machine()}, {os.cpu_count()} cores",
              "python": sys.version.split()[0], "within": WITHIN, "seeds": cases}
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

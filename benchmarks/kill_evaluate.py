"""Kills survived by an evaluation: `evaluate.py --benchmark` SIGKILLed while it writes new results over old.

Two sets of run records of a small grid (2 runs of `AmphibianHuntEasy-v1`, 3 episodes each: no models
needed, `evaluate.py --benchmark` counts recorded runs) give two different result sets, "old" and "new".
Each of ``--kills`` rounds puts the old set in place, starts the evaluation that writes the new one, and
kills it with SIGKILL: every second round at a random moment of the run's duration, the others at a random
moment 0-0.4 s after its results' staging folder appears (inside the write). Then `pipeline.atomic.recover`
runs (as the next writer or `pipeline.headline` would) and every file of the set must be the old set's, or
every one the new set's: a mix fails the run. Writes a JSON summary.

Run: `.venv/bin/python benchmarks/kill_evaluate.py --kills 20` (about 2 minutes on 2 cores); the short form in
`make test` (tests/test_result_sets.py) kills 4 times.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from pipeline import run_records as rr
from pipeline.atomic import JOURNAL, STAGING_PREFIX, recover
from pipeline.benchmark import RESULT_FILES
from pipeline.eval_cache import code_identity

ROOT = Path(__file__).resolve().parents[1]
ENV = "AmphibianHuntEasy-v1"


def synthetic_records(folder: Path, scores: tuple[float, ...]) -> Path:
    """Run records of a 3-episode easy grid ``grid``, one run per score."""
    for seed, score in enumerate(scores):
        trial = f"ppo-{ENV}-s{seed}"
        row = {"sweep": "grid", "trial": trial, "configuration": "ppo", "algo": "ppo",
               "model": f"runs/sweeps/grid/trials/{trial}/model.zip", "world_kwargs": {},
               "severity_levels": None, "env": ENV, "seed": seed, "severity": None, "env_kwargs": {},
               "episodes": 3, "eval_seed": 10000, "score_value": score, "normalized_score": score,
               "score_ci95": [score - 0.1, score], "capture_rate": score, "normalized_capture_rate": score,
               "value_rate": score, "normalized_value_rate": score, "mean_time_to_first_capture_s": 0.5,
               "mean_energy_j": 0.2, "mean_debris_taken": 0.0, "env_steps": 1000, "wall_clock_s": 10.0,
               "source": "trial"}
        rr.write_record(folder, rr.make_record(row, code_identity(), trial, "a synthetic grid"))
    return folder


def benchmark_argv(work: Path, records: Path, out: Path) -> list[str]:
    """evaluate.py --benchmark of the synthetic grid (its sweep dir absent: the records stand for it)."""
    return [sys.executable, "evaluate.py", "--benchmark", str(work / "grid"), "--records", str(records),
            "--out", str(out), "--eval-cache", str(work / "cache")]


def result_set(out: Path) -> dict[str, bytes]:
    return {n: (out / n).read_bytes() for n in RESULT_FILES if (out / n).is_file()}


def kill_during_benchmark(argv: list[str], out: Path, rng: np.random.Generator, duration: float,
                          in_write: bool) -> tuple[bool, bool]:
    """Start ``argv`` (an evaluate.py --benchmark into ``out``) and SIGKILL it: at a random moment of its
    ``duration`` (s), or (``in_write``) 0-0.4 s after its staging folder appears. Returns (killed before it
    ended, a staging folder was left)."""
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if in_write:
        while proc.poll() is None and not list(out.glob(f"{STAGING_PREFIX}*")):
            time.sleep(0.002)
        time.sleep(rng.uniform(0.0, 0.4))
    else:
        time.sleep(rng.uniform(0.2, 1.0) * duration)
    killed = proc.poll() is None
    if killed:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    return killed, bool(list(out.glob(f"{STAGING_PREFIX}*")))


def kill_evaluations(work: Path, kills: int, seed: int = 0) -> dict:
    """The rounds of the module doc in ``work``; raises AssertionError on a mixed set."""
    old_out, new_out, out = work / "old", work / "new", work / "results"
    old_records = synthetic_records(work / "records-old", (0.5, 1.0))
    new_records = synthetic_records(work / "records-new", (0.25, 0.75))
    duration = 0.0
    for records, where in ((old_records, old_out), (new_records, new_out)):
        start = time.perf_counter()
        subprocess.run(benchmark_argv(work, records, where), cwd=ROOT, check=True, capture_output=True,
                       timeout=600)
        duration = time.perf_counter() - start  # the new set's run: its references come from the cache, as below
    old, new = result_set(old_out), result_set(new_out)
    assert old.keys() == new.keys() and all(old[n] != new[n] for n in ("benchmark.json", "benchmark.md"))
    rng = np.random.default_rng(seed)
    killed = left_staging = journals = came_out_old = came_out_new = 0
    for k in range(kills):
        shutil.rmtree(out, ignore_errors=True)
        shutil.copytree(old_out, out)
        hit, staged = kill_during_benchmark(benchmark_argv(work, new_records, out), out, rng, duration, k % 2 == 1)
        killed += hit
        left_staging += staged
        journals += any((d / JOURNAL).is_file() for d in out.glob(f"{STAGING_PREFIX}*"))
        recover(out)
        got = result_set(out)
        if got not in (old, new):
            raise AssertionError(f"kill {k}: a mix of old and new results "
                                 f"({sorted(n for n in got if got[n] != old.get(n))} new)")
        assert not list(out.glob(f"{STAGING_PREFIX}*")), f"kill {k}: a staging folder outlived recover"
        came_out_old += got == old
        came_out_new += got == new
    return {"kills": kills, "killed_before_the_end": killed, "left_a_staging_folder": left_staging,
            "of_them_with_the_journal_written": journals,
            "old_set_after_recover": came_out_old, "new_set_after_recover": came_out_new, "mixed": 0,
            "run_s": round(duration, 2), "files": list(old)}


def main(argv: list[str] | None = None) -> int:
    import tempfile

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(ROOT / "results" / "kill_evaluate.json"))
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        result = kill_evaluations(Path(d), args.kills, args.seed)
    result["date"] = time.strftime("%Y-%m-%d")
    print(json.dumps(result, indent=1))
    from pipeline.atomic import write_text_atomic

    write_text_atomic(args.out, json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

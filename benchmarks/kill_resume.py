"""Kills survived: `train.py` SIGKILLed again and again and resumed each time, with nothing lost.

A short PPO run (4 envs of `AmphibianHuntEasy-v2`, a checkpoint every 128 env steps) is started, killed with
SIGKILL, resumed with `--resume` from its latest complete checkpoint (started afresh with `--force` while it
has none), killed again, ``--kills`` times, then let finish. Every third kill waits for a checkpoint write
(a file in the checkpoints' `.partial` folder) and lands inside it; the others fall at a moment drawn from a
seeded Generator: 1-5 checkpoints into the attempt, then 0-0.3 s. After each kill, every checkpoint zip on
disk must be readable; at the end the run must have finished (exit 0), its model load with at least the run's steps,
and the TensorBoard curve (`time/fps` steps over every attempt's event file) have no rollout missing (no gap
of two rollouts) and no more repeats per kill than one checkpoint interval's rollouts. Writes a JSON summary.

Run: `.venv/bin/python benchmarks/kill_resume.py --kills 20` (about 4 minutes on 2 cores); the short form in
`make test` (tests/test_kill_resume.py) kills 3 times.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np

from pipeline.training import latest_checkpoint

ROOT = Path(__file__).resolve().parents[1]
N_ENVS, N_STEPS, EVERY = 4, 32, 128
ROLLOUT = N_ENVS * N_STEPS
FLAGS = ["--algo", "ppo", "--env", "AmphibianHuntEasy-v2", "--n-envs", str(N_ENVS), "--checkpoint-every",
         str(EVERY), "--eval-every", "100000", "--eval-episodes", "2", "--no-progress", "-p", f"n_steps={N_STEPS}",
         "-p", "batch_size=64", "-p", "n_epochs=1"]


def _command(run: Path, timesteps: int) -> list[str]:
    ckpt = latest_checkpoint(run)
    if ckpt is not None:
        return [sys.executable, "train.py", "--resume", str(ckpt), "--no-progress"]
    return [sys.executable, "train.py", *FLAGS, "--timesteps", str(timesteps), "--run-dir", str(run), "--force"]


def _wait_for_write(p: subprocess.Popen, partial: Path, limit_s: float) -> bool:
    """Poll until a checkpoint file is being written (True) or the attempt ends or the time is up (False)."""
    end = time.monotonic() + limit_s
    while time.monotonic() < end and p.poll() is None:
        if partial.is_dir() and any(partial.iterdir()):
            return True
        time.sleep(0.0005)
    return False


def _wait_for_checkpoints(p: subprocess.Popen, folder: Path, n: int, limit_s: float) -> None:
    """Poll until ``n`` more complete checkpoints than now are on disk, or the attempt ends or the time is up."""
    def count() -> int:
        return len(list(folder.glob("rl_model_*_steps.zip"))) if folder.is_dir() else 0

    target = count() + n
    end = time.monotonic() + limit_s
    while time.monotonic() < end and p.poll() is None and count() < target:
        time.sleep(0.002)


def tb_steps(run: Path) -> list[int]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    steps = []
    for f in sorted((run / "tb").rglob("events.out.tfevents.*")):
        ea = EventAccumulator(str(f))
        ea.Reload()
        if "time/fps" in ea.Tags()["scalars"]:
            steps += [e.step for e in ea.Scalars("time/fps")]
    return steps


def kill_and_resume(run: Path, kills: int, seed: int = 0, timesteps: int | None = None) -> dict:
    """Kill and resume a run of ``timesteps`` (default 1000 per kill and 2000 more: an attempt killed at random
    gets at most 5 checkpoints, 640 steps, past its start, so every kill falls before the run's end)."""
    timesteps = timesteps or 1000 * kills + 2000
    rng = np.random.default_rng(seed)
    inside = at_random = finished_early = 0
    for k in range(kills):
        p = subprocess.Popen(_command(run, timesteps), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        if k % 3 == 0:
            hit = _wait_for_write(p, run / "checkpoints" / ".partial", limit_s=120)
        else:  # a random moment after 1-5 more checkpoints, so every kill falls before the run's end
            _wait_for_checkpoints(p, run / "checkpoints", int(rng.integers(1, 6)), limit_s=120)
            time.sleep(rng.uniform(0.0, 0.3))
            hit = False
        if p.poll() is not None:  # it finished (or failed) before the kill
            finished_early += 1
            err = p.stderr.read().decode()
            if p.returncode != 0:
                raise AssertionError(f"attempt {k} exited {p.returncode}: {err[-500:]}")
            break
        p.kill()
        p.wait()
        p.stderr.close()
        inside += hit
        at_random += not hit
        for z in (run / "checkpoints").glob("rl_model_*_steps.zip"):
            assert zipfile.is_zipfile(z) and zipfile.ZipFile(z).testzip() is None, f"unreadable {z} after kill {k}"
    last = subprocess.run(_command(run, timesteps), cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert last.returncode == 0, last.stderr[-800:]
    from agents.policy import load_model  # torch: only once the run is done

    model = load_model("ppo", run / "model.zip")
    assert model.num_timesteps >= timesteps, model.num_timesteps
    steps = tb_steps(run)
    unique = sorted(set(steps))
    gaps = np.diff([0, *unique])
    repeats = len(steps) - len(unique)
    kills_done = inside + at_random
    # a resumed attempt logs from its checkpoint's step, which may fall a few env steps past the last point
    # logged before the kill; a lost rollout would leave a gap of two
    assert gaps.max() < 2 * ROLLOUT, f"the curve has a gap of {gaps.max()} steps"
    assert repeats <= kills_done * (EVERY // ROLLOUT + 1), f"{repeats} repeated points over {kills_done} kills"
    return {"kills": kills_done, "inside_a_write": inside, "at_random": at_random, "finished_before_a_kill":
            finished_early, "final_steps": int(model.num_timesteps), "curve_points": len(steps),
            "repeated_points": repeats, "widest_gap": int(gaps.max()), "checkpoint_every": EVERY,
            "rollout": ROLLOUT, "survived": True}


def main(argv: list[str] | None = None) -> int:
    import tempfile

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timesteps", type=int, default=None, help="the run's env steps (default 1000 per kill + 2000)")
    ap.add_argument("--out", default=str(ROOT / "results" / "kill_resume.json"))
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        result = kill_and_resume(Path(d) / "run", args.kills, args.seed, args.timesteps)
    result["date"] = time.strftime("%Y-%m-%d")
    print(json.dumps(result, indent=1))
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

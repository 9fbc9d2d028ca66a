"""Concurrency and disk faults: one train.py per run folder (a second one refuses, naming the holder; a lock
left by a killed run is taken over), and a full or read-only disk is a one-line error with exit 2 that leaves
the last complete checkpoint as it was."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.errors import ConfigError
from pipeline.run_lock import LOCK, run_lock

ROOT = Path(__file__).resolve().parents[1]
TINY = ["--algo", "ppo", "--env", "AmphibianHuntEasy-v2", "--n-envs", "4", "--checkpoint-every", "128",
        "--eval-every", "100000", "--eval-episodes", "2", "--no-progress", "-p", "n_steps=32", "-p",
        "batch_size=64", "-p", "n_epochs=1"]


def test_a_second_holder_of_a_run_folder_is_refused_naming_the_first(tmp_path):
    with run_lock(tmp_path / "run"):
        with pytest.raises(ConfigError, match=rf"in use by pid {os.getpid()} on "):
            with run_lock(tmp_path / "run"):
                pass
    with run_lock(tmp_path / "run"):  # released at the block's end: free again
        pass


def test_train_on_a_folder_in_use_refuses_in_one_line_exit_2(tmp_path):
    run = tmp_path / "run"
    with run_lock(run):
        out = subprocess.run([sys.executable, "train.py", *TINY, "--timesteps", "256", "--run-dir", str(run)],
                             cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 2, out.stderr
    (line,) = out.stderr.strip().splitlines()
    assert f"in use by pid {os.getpid()}" in line and "--run-dir" in line
    assert not (run / "config.yaml").exists()  # it wrote nothing there


def test_a_lock_left_by_a_killed_process_is_taken_over(tmp_path):
    run = tmp_path / "run"
    code = (f"import sys, time\nsys.path.insert(0, {str(ROOT)!r})\nfrom pipeline.run_lock import run_lock\n"
            f"with run_lock({str(run)!r}):\n    print('held', flush=True)\n    time.sleep(600)\n")
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(ConfigError, match=f"pid {holder.pid}"):
        with run_lock(run):
            pass
    holder.send_signal(signal.SIGKILL)
    holder.wait(timeout=30)
    assert json.loads((run / LOCK).read_text())["pid"] == holder.pid  # its record is left behind
    with run_lock(run):  # stale: taken over
        assert json.loads((run / LOCK).read_text())["pid"] == os.getpid()


def test_a_read_only_run_folder_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    import pipeline.run_lock as rl
    import train

    def refuse(path, *args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system", str(path))

    monkeypatch.setattr(rl.os, "open", refuse)
    assert train.main([*TINY, "--timesteps", "256", "--run-dir", str(tmp_path / "ro")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "cannot write the run folder" in line and "Read-only file system" in line


def test_a_full_disk_mid_run_is_one_line_exit_2_and_keeps_the_last_checkpoint(tmp_path, monkeypatch, capsys):
    import pipeline.train_callbacks as tc
    import train
    from agents.policy import load_model

    real, calls = tc._save_checkpoint, []

    def fill_up(model, folder, prefix="rl_model"):
        calls.append(time.time())
        if len(calls) >= 2:  # the second checkpoint finds the disk full
            raise OSError(errno.ENOSPC, "No space left on device", str(Path(folder) / f"{prefix}.zip.tmp"))
        return real(model, folder, prefix)

    monkeypatch.setattr(tc, "_save_checkpoint", fill_up)
    run = tmp_path / "run"
    assert train.main([*TINY, "--timesteps", "512", "--run-dir", str(run)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "No space left on device" in line and "last complete checkpoint is kept" in line
    (ckpt,) = (run / "checkpoints").glob("rl_model_*_steps.zip")
    assert load_model("ppo", ckpt).num_timesteps >= 128  # whole and loadable


WRITER = """
import json, sys
sys.path.insert(0, {root!r})
from pipeline.atomic import write_text_atomic
me = sys.argv[1]
for i in range(40):
    write_text_atomic({path!r}, json.dumps({{"writer": me, "i": i, "pad": [me] * 200_000}}))
"""


def test_two_writers_of_one_results_file_leave_it_whole_at_every_moment(tmp_path):
    """Two processes rewrite one 1.2 MB JSON file 40 times each while this one reads it: every read parses and
    is one writer's, and the file left is whole (a plain write_text shows readers half-written files)."""
    path = tmp_path / "benchmark.json"
    path.write_text(json.dumps({"writer": "old", "i": -1, "pad": []}))
    code = WRITER.format(root=str(ROOT), path=str(path))
    writers = [subprocess.Popen([sys.executable, "-c", code, name]) for name in ("a", "b")]
    reads = 0
    while any(w.poll() is None for w in writers):
        data = json.loads(path.read_text())
        assert data["writer"] in ("old", "a", "b") and set(data["pad"]) <= {data["writer"]}
        reads += 1
    assert all(w.returncode == 0 for w in writers) and reads > 10
    final = json.loads(path.read_text())
    assert final["writer"] in ("a", "b") and final["i"] == 39
    assert sorted(p.name for p in tmp_path.iterdir()) == ["benchmark.json"]  # no temporary file left

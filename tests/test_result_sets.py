"""The benchmark's results as one set of files (`pipeline.atomic.file_set`): a writer killed at any point, a
full disk or two writers leave the old set or a new one whole once `recover` has run, never one file of each.
The long form of the kills is `benchmarks/kill_resume.py --evaluate` (docs/reliability.md)."""

from __future__ import annotations

import errno
import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.atomic import STAGING_PREFIX, file_set, recover

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from kill_evaluate import benchmark_argv, kill_evaluations, synthetic_records  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("a.json", "b.md", "c.png")

# a writer that SIGKILLs itself at a chosen point of its commit: "staged" (the new files written, no journal
# yet) or before its k-th move into the folder (k = 0: the journal written, nothing moved)
KILLED_WRITER = """
import os, signal, sys
from pathlib import Path
sys.path.insert(0, {root!r})
from pipeline import atomic
folder, point = Path(sys.argv[1]), sys.argv[2]
real, moves = os.replace, [0]
def replace(src, dst):
    if Path(dst).parent == folder:
        if point != "staged" and moves[0] == int(point):
            os.kill(os.getpid(), signal.SIGKILL)
        moves[0] += 1
    real(src, dst)
atomic.os.replace = replace
with atomic.file_set(folder, {names!r}) as fs:
    fs.write_text("a.json", "new a")
    fs.write_text("b.md", "new b")
    if point == "staged":
        os.kill(os.getpid(), signal.SIGKILL)
"""


def _old_set(folder: Path) -> None:
    folder.mkdir(exist_ok=True)
    for name in NAMES:
        (folder / name).write_text(f"old {name[0]}")


def _contents(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in sorted(folder.iterdir()) if p.is_file()}


@pytest.mark.parametrize("point", ["staged", "0", "1"])
def test_a_writer_killed_inside_its_commit_leaves_the_old_or_the_new_set_after_recover(tmp_path, point):
    folder = tmp_path / "results"
    _old_set(folder)
    code = KILLED_WRITER.format(root=str(ROOT), names=NAMES)
    done = subprocess.run([sys.executable, "-c", code, str(folder), point], timeout=60)
    assert done.returncode == -signal.SIGKILL
    (staging,) = folder.glob(f"{STAGING_PREFIX}*")  # what the kill left
    if point == "1":
        assert _contents(folder) == {"a.json": "new a", "b.md": "old b", "c.png": "old c"}  # a mix, until ...
    (line,) = recover(folder)
    assert line.endswith("discarded" if point == "staged" else "committed")
    old = {"a.json": "old a", "b.md": "old b", "c.png": "old c"}
    new = {"a.json": "new a", "b.md": "new b"}  # c.png is not in the new set: removed with its commit
    assert _contents(folder) == (old if point == "staged" else new)
    assert not staging.exists() and recover(folder) == []


def test_a_live_writers_staging_is_left_to_it(tmp_path):
    folder = tmp_path / "results"
    _old_set(folder)
    with file_set(folder, NAMES) as fs:
        fs.write_text("a.json", "new a")
        assert recover(folder) == []  # ours, and we are alive
        assert fs.staging.is_dir()
    assert _contents(folder) == {"a.json": "new a"}
    assert not list(folder.glob(f"{STAGING_PREFIX}*"))


def test_a_writer_that_fails_leaves_the_old_set_and_no_staging(tmp_path):
    folder = tmp_path / "results"
    _old_set(folder)
    with pytest.raises(OSError, match="No space"):
        with file_set(folder, NAMES) as fs:
            fs.write_text("a.json", "new a")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert _contents(folder) == {"a.json": "old a", "b.md": "old b", "c.png": "old c"}
    assert not list(folder.glob(f"{STAGING_PREFIX}*"))
    with pytest.raises(ValueError, match="not a file of this set"):
        with file_set(folder, NAMES) as fs:
            fs.path("d.txt")


SET_WRITER = """
import sys
sys.path.insert(0, {root!r})
from pipeline.atomic import file_set
me = sys.argv[1]
for i in range(25):
    with file_set({folder!r}, {names!r}) as fs:
        for name in {names!r}:
            fs.write_text(name, f"{{me}} {{i}} " + me * 100_000)
"""


def test_two_writers_of_one_results_folder_leave_one_whole_set(tmp_path):
    folder = tmp_path / "results"
    _old_set(folder)
    code = SET_WRITER.format(root=str(ROOT), folder=str(folder), names=NAMES)
    writers = [subprocess.Popen([sys.executable, "-c", code, name]) for name in ("a", "b")]
    reads = 0
    while any(w.poll() is None for w in writers):
        for text in _contents(folder).values():  # each file whole at every moment
            head = text.split(" ")[0]
            assert head == "old" or text.endswith(head * 100_000)
        reads += 1
    assert all(w.returncode == 0 for w in writers) and reads > 5
    final = _contents(folder)
    heads = {tuple(t.split(" ", 2)[:2]) for t in final.values()}
    assert len(heads) == 1 and next(iter(heads))[1] == "24"  # one writer's last set, every file of it
    assert sorted(final) == sorted(NAMES) and not list(folder.glob(f"{STAGING_PREFIX}*"))


# ---- evaluate.py --benchmark itself ----

def test_evaluate_benchmark_killed_at_random_moments_leaves_the_old_or_the_new_results(tmp_path):
    r = kill_evaluations(tmp_path, kills=4, seed=0)
    assert r["mixed"] == 0 and r["killed_before_the_end"] >= 2  # the kills fell inside the runs, not after
    assert r["old_set_after_recover"] + r["new_set_after_recover"] == 4


def test_a_full_disk_during_the_benchmark_is_one_line_exit_2_and_keeps_the_old_results(tmp_path, monkeypatch,
                                                                                       capsys):
    import evaluate
    import pipeline.benchmark as pb

    records = synthetic_records(tmp_path / "runs", (0.5, 1.0))
    out = tmp_path / "results"
    _old_set(out)
    before = _contents(out)

    def full(results, path):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(pb, "plot_profile", full)
    assert evaluate.main(benchmark_argv(tmp_path, records, out)[2:]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "No space left on device" in line and "results already there are kept" in line
    assert _contents(out) == before and not list(out.glob(f"{STAGING_PREFIX}*"))
    assert json.loads(next(records.rglob("*.json")).read_text())["trial"]  # the records stand too

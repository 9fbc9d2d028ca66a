"""Files that are whole or absent, and sets of files that are all old or all new.

One file: written under a temporary name in its own folder and renamed over the old one (`os.replace`,
atomic on POSIX), so a reader, a kill mid-write or a second writer of the same file sees the old file or a new
one, never a mix (two writers: the last rename wins, whole).

A set of files in one folder (the benchmark's benchmark.json, benchmark.md and its figures; `file_set`): the
new files are written into a staging folder beside them (``<folder>/.staging-<pid>-<token>/``); once all are
there, a journal (``COMMIT``: the names to move in and those to remove) is written whole, and only then are
the files renamed over the old ones, under an exclusive lock on the folder (two writers commit one after the
other: the last set wins, whole). A kill before the journal leaves the old set and a staging folder that the
next `recover` removes; a kill after it leaves a journal that `recover` carries out. `recover` runs before
every writer of a set and every reader of one (`evaluate.py --benchmark`, `pipeline.headline`), so what they
see is the old set or the new set, never a mix.
"""

from __future__ import annotations

import fcntl
import json
import os
import secrets
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

STAGING_PREFIX = ".staging-"
JOURNAL = "COMMIT"


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that read it still know the format) to write in
    the block; renamed over ``path`` when the block ends without an exception, removed otherwise."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


@contextmanager
def _folder_lock(folder: Path) -> Iterator[None]:
    """An exclusive flock on the folder itself (no lock file to leave behind; released when the process dies)."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # (closing releases the lock)


class FileSet:
    """New versions of ``names`` (file names in ``folder``) staged and committed together (module doc). A
    name of the set that this writer does not write is removed at the commit: the set is the new one whole."""

    def __init__(self, folder: str | Path, names: tuple[str, ...]):
        self.folder = Path(folder)
        self.names = tuple(names)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.staging = self.folder / f"{STAGING_PREFIX}{os.getpid()}-{secrets.token_hex(4)}"
        self.staging.mkdir()
        self.written: list[str] = []

    def path(self, name: str) -> Path:
        """Where to write the new ``name`` (in the staging folder)."""
        if name not in self.names:
            raise ValueError(f"{name!r} is not a file of this set ({', '.join(self.names)})")
        if name not in self.written:
            self.written.append(name)
        return self.staging / name

    def write_text(self, name: str, text: str) -> None:
        self.path(name).write_text(text)

    def commit(self) -> None:
        """The journal first (whole: written, flushed to disk, renamed), then the moves it lists."""
        journal = {"write": [n for n in self.written if (self.staging / n).is_file()],
                   "remove": [n for n in self.names if n not in self.written]}
        for name in journal["write"]:
            with open(self.staging / name, "rb") as f:
                os.fsync(f.fileno())
        with _folder_lock(self.folder):
            tmp = self.staging / f".{JOURNAL}.tmp"
            with open(tmp, "w") as f:
                json.dump(journal, f)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.staging / JOURNAL)
            _carry_out(self.staging, self.folder)

    def discard(self) -> None:
        """Drop a set not yet committed (one with its journal written is carried out by `recover`)."""
        if self.staging.is_dir() and not (self.staging / JOURNAL).is_file():
            shutil.rmtree(self.staging, ignore_errors=True)


def _carry_out(staging: Path, folder: Path) -> None:
    """The journal's moves and removals (each idempotent: a move already made has left staging), then the
    staging folder goes; the caller holds the folder's lock."""
    journal = json.loads((staging / JOURNAL).read_text())
    for name in journal["write"]:
        if (staging / name).is_file():
            os.replace(staging / name, folder / name)
    for name in journal["remove"]:
        (folder / name).unlink(missing_ok=True)
    (staging / JOURNAL).unlink()
    shutil.rmtree(staging, ignore_errors=True)


def _writer_alive(staging: Path) -> bool:
    try:
        pid = int(staging.name.removeprefix(STAGING_PREFIX).split("-")[0])
    except ValueError:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def recover(folder: str | Path) -> list[str]:
    """Finish what killed writers of file sets in ``folder`` left: a journal written is carried out (the new
    set), a staging folder without one is removed (the old set stands); a live writer's staging is left to it.
    Returns what it did, one line per staging folder."""
    folder = Path(folder)
    done: list[str] = []
    if not folder.is_dir():
        return done
    for staging in sorted(folder.glob(f"{STAGING_PREFIX}*")):
        if not staging.is_dir():
            continue
        with _folder_lock(folder):
            if not staging.is_dir():  # another recover got there first
                continue
            if (staging / JOURNAL).is_file():
                _carry_out(staging, folder)
                done.append(f"{staging.name}: committed")
            elif not _writer_alive(staging):
                shutil.rmtree(staging, ignore_errors=True)
                done.append(f"{staging.name}: discarded")
    return done


@contextmanager
def file_set(folder: str | Path, names: tuple[str, ...]) -> Iterator[FileSet]:
    """A `FileSet` to write in the block, committed when it ends without an exception, discarded otherwise.
    Killed writers' leftovers in the folder are recovered first."""
    recover(folder)
    fs = FileSet(folder, names)
    try:
        yield fs
        fs.commit()
    finally:
        fs.discard()

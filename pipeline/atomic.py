"""Files that are whole or absent: each is written under a temporary name in its own folder and renamed over
the old one (`os.replace`, atomic on POSIX), so a reader, a kill mid-write or a second writer of the same file
sees the old file or a new one, never a mix (two writers: the last rename wins, whole)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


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

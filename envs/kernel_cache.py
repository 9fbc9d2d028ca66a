"""numba's on-disk kernel cache, made safe for several processes at once.

numba (0.68) saves a compiled kernel by reading the function's cache index, taking the first free data file
name, writing the index, then the data (`numba.core.caching.IndexDataCacheFile.save`), with no lock. Two
processes that compile one function for two argument types at the same moment (the two halves of
`pipeline.warm_cache`, two test workers, two Ray trials: the measurements mode's state record is a type of
its own) can both take ``<fn>.1.nbc``; the index then sends one type to the machine code compiled for the
other, which runs on the wrong record layout without an error (CI once saw a measurements observation
written at the other modes' offsets). Here every save and load holds a lock on the cache directory
(exclusive to save, shared to load), and a loaded kernel compiled for another signature is refused, so
numba compiles it again and overwrites the entry (this mends a cache the race spoiled before this lock).

`install` runs when `envs` is imported, before any kernel module is: numba makes a function's cache file
object when it decorates the function. Without ``fcntl`` (Windows) numba's own class stays.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from typing import Any

from numba.core import caching

try:
    import fcntl
except ImportError:  # pragma: no cover - not on the platforms this project runs on
    fcntl = None

LOCK_NAME = "kernel-cache.lock"  # one per cache directory (a __pycache__ beside the kernels' source)


@contextlib.contextmanager
def _locked(cache_path: str, exclusive: bool) -> Iterator[None]:
    try:
        f = open(os.path.join(cache_path, LOCK_NAME), "ab")
    except OSError:  # a directory not there yet (nothing cached to load) or read-only: nothing to guard
        yield
        return
    with f:
        fcntl.flock(f, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def compiled_for(key: Any, data: Any) -> bool:
    """Whether a cached kernel (a reduced CompileResult: its fourth item is the signature it was compiled
    for) was compiled for the argument types of its index ``key`` (its first item). Other cached data pass."""
    args = key[0] if isinstance(key, tuple) and key else None
    signature = data[3] if isinstance(data, tuple) and len(data) > 3 else None
    if not isinstance(args, tuple) or not hasattr(signature, "args"):
        return True
    return tuple(signature.args) == args


class LockedIndexDataCacheFile(caching.IndexDataCacheFile):
    """numba's index-and-data cache file, each save and load under the cache directory's lock."""

    def save(self, key: Any, data: Any) -> None:
        with _locked(self._cache_path, exclusive=True):
            super().save(key, data)

    def load(self, key: Any) -> Any:
        with _locked(self._cache_path, exclusive=False):
            data = super().load(key)
        return data if data is None or compiled_for(key, data) else None


def install() -> None:
    """Make numba's caches use `LockedIndexDataCacheFile` (idempotent)."""
    if fcntl is not None:
        caching.IndexDataCacheFile = LockedIndexDataCacheFile

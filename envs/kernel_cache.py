"""numba's on-disk kernel cache, made safe for kernels compiled in several processes.

Two faults of numba (0.68) met here, both when one kernel is compiled for two record types (the
measurements mode's state record is a type of its own, and so is each ``max_insects``):

* **Symbol names.** numba names a record type in a compiled symbol by a per-process counter
  (`numba.core.types.Record.mangling_args`, numba/numba#7654 on GitHub), and a function by another counter. A kernel
  compiled for the features record in one process and for the measurements record in another can get the
  same symbol; a process that loads both from the cache links both calls to one body (numba/numba#10486 on GitHub).
  CI saw it: after any features env, a measurements env's step ran the features record's ``observe``, whose
  history is empty, and wrote its observation at the other modes' offsets, without an error. Here a record
  type's symbol comes from its layout (a hash of its name, which lists every field, offset and size).
* **Saving.** numba saves a kernel by reading the function's index, taking the first free data file name
  and writing the index, then the data, with no lock: two processes saving at once (warm_cache's two halves,
  two test workers, two Ray trials) can lose entries or leave one signature's entry on another's data. Here
  every save and load holds a lock on the cache directory (exclusive to save, shared to load), and a loaded
  kernel compiled for another signature is refused (numba compiles it again).

The cache files carry a tag (`TAG`) of their own, so no kernel compiled under numba's counter-based names
is ever loaded beside these. `install` runs when `envs` is imported, before any kernel module is: numba
binds a function's cache file when it decorates the function. Without ``fcntl`` (Windows) saves go unlocked.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from collections.abc import Iterator
from typing import Any

from numba.core import caching, types

try:
    import fcntl
except ImportError:  # pragma: no cover - not on the platforms this project runs on
    fcntl = None

TAG = "ah1"  # in every cache file's name: ``<function>-<line>.py311.ah1.nbi``
LOCK_NAME = "kernel-cache.lock"  # one per cache directory (a __pycache__ beside the kernels' source)


def record_mangling_args(record: types.Record) -> tuple[str, tuple[int]]:
    """A record type's part of a compiled symbol: the same in every process, different for every layout."""
    return type(record).__name__, (int(hashlib.sha256(record.name.encode()).hexdigest()[:15], 16),)


@contextlib.contextmanager
def _locked(cache_path: str, exclusive: bool) -> Iterator[None]:
    if fcntl is None:
        yield
        return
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
    """numba's index-and-data cache file under `TAG`, each save and load under the cache directory's lock."""

    def __init__(self, cache_path: str, filename_base: str, source_stamp: Any) -> None:
        super().__init__(cache_path, f"{filename_base}.{TAG}", source_stamp)

    def save(self, key: Any, data: Any) -> None:
        with _locked(self._cache_path, exclusive=True):
            super().save(key, data)

    def load(self, key: Any) -> Any:
        with _locked(self._cache_path, exclusive=False):
            data = super().load(key)
        return data if data is None or compiled_for(key, data) else None


def install() -> None:
    """Layout-named record symbols and the locked, tagged cache file for every kernel decorated from now on
    (idempotent)."""
    types.Record.mangling_args = property(record_mangling_args)
    caching.IndexDataCacheFile = LockedIndexDataCacheFile

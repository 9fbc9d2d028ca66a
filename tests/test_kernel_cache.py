"""The numba kernel cache under several processes at once (`envs.kernel_cache`): no index entry may send one
signature to machine code compiled for another (CI once ran a measurements env on the other modes' kernel)."""

import subprocess
import sys

import numba
from numba.core import caching, types
from numba.core.typing import signature

import envs  # noqa: F401  (installs the locked cache file)
from envs.hunt import core
from envs.kernel_cache import LockedIndexDataCacheFile

STAMP = ("source stamp", 1)
WRITER = """
import sys
import envs  # noqa: F401
from numba.core import caching
f = caching.IndexDataCacheFile(sys.argv[1], "fn", {stamp!r})
for i in range({n}):
    f.save((sys.argv[2], i), (sys.argv[2], i))
"""


def test_importing_envs_gives_every_kernel_the_locked_cache_file():
    assert caching.IndexDataCacheFile is LockedIndexDataCacheFile
    from agents import oracle

    kernels = [getattr(m, n) for m in (core, oracle) for n in dir(m)]
    kernels = [k for k in kernels if isinstance(k, numba.core.registry.CPUDispatcher) and k._cache is not None
               and hasattr(k._cache, "_cache_file")]
    assert len(kernels) > 5
    assert all(type(k._cache._cache_file) is LockedIndexDataCacheFile for k in kernels)


def test_two_processes_saving_into_one_index_keep_every_entry_with_its_own_data(tmp_path):
    """numba's own save loses and crosses entries here (measured: 20-80 of 600 keys led to another key's
    data, 90-210 lost); under the lock each of the 600 keys is indexed and loads its own data."""
    n = 300
    code = WRITER.format(stamp=STAMP, n=n)
    procs = [subprocess.Popen([sys.executable, "-c", code, str(tmp_path), tag]) for tag in ("a", "b")]
    assert [p.wait(timeout=120) for p in procs] == [0, 0]
    f = LockedIndexDataCacheFile(str(tmp_path), "fn", STAMP)
    index = f._load_index()
    assert sorted(index) == sorted((tag, i) for tag in "ab" for i in range(n))
    assert all(f.load(key) == key for key in index)


def test_a_kernel_compiled_for_another_signature_is_refused(tmp_path):
    f = LockedIndexDataCacheFile(str(tmp_path), "fn", STAMP)
    ints, floats = (types.int64,), (types.float64,)
    compiled = ("library", "fndesc", "environment", signature(types.void, *floats))
    f.save((ints, "magic"), compiled)  # the spoiled entry a race leaves: int64 leads to float64's code
    f.save((floats, "magic"), compiled)
    assert f.load((ints, "magic")) is None  # numba compiles it again
    assert f.load((floats, "magic")) == compiled
    assert f.load((types.UniTuple(types.int64, 2), "magic")) is None  # never saved

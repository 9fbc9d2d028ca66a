"""The numba kernel cache across processes (`envs.kernel_cache`): no kernel may run another record type's
machine code (CI once ran a measurements env's step on the features record's kernel)."""

import subprocess
import sys

import gymnasium as gym
import numba
import numpy as np
from numba.core import caching, types
from numba.core.itanium_mangler import mangle_type_or_value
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


MANGLE = """
import envs  # noqa: F401
from numba import from_dtype
from numba.core.itanium_mangler import mangle_type_or_value
from envs.hunt.core import state_dtype
records = [from_dtype(state_dtype(8, f)) for f in (5, 4, 3, 0)]  # made in the opposite order to the test's
print(mangle_type_or_value(records[2]), mangle_type_or_value(records[3]))
"""


def test_a_record_types_symbol_is_its_layouts_in_every_process():
    """numba's own name is a per-process counter: two processes that made their record types in another order
    (or compiled other kernels first) name two layouts alike, and a process loading both links one body."""
    names = [mangle_type_or_value(numba.from_dtype(core.state_dtype(8, f))) for f in (0, 3)]
    assert names[0] != names[1]
    out = subprocess.run([sys.executable, "-c", MANGLE], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split() == [names[1], names[0]]


def test_every_kernel_loaded_for_two_record_types_has_two_symbols():
    """The state records of features and measurements mode, from the cache or compiled here: each kernel's
    overloads keep symbols of their own (CI's cache, written by two processes, gave ``observe`` one)."""
    for mode in ("features", "measurements"):
        env = gym.make("AmphibianHunt-v1", obs_mode=mode)
        env.reset(seed=0)
        env.step(np.zeros(env.action_space.shape, env.action_space.dtype))
    kernels = [getattr(core, n) for n in dir(core)]
    kernels = [k for k in kernels if isinstance(k, numba.core.registry.CPUDispatcher) and len(k.overloads) > 1]
    assert "observe" in [k.__name__ for k in kernels]
    for k in kernels:
        names = [cres.fndesc.mangled_name for cres in k.overloads.values()]
        assert len(set(names)) == len(names), k.__name__


def test_two_processes_saving_into_one_index_keep_every_entry_with_its_own_data(tmp_path):
    """numba's own save loses and crosses entries here (seven runs: 20-80 of 600 keys led to another key's
    data, 87-214 were lost); under the lock each of the 600 keys is indexed and loads its own data."""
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

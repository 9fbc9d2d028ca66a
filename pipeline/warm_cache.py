"""Compile the numba kernels into their on-disk cache once, before many processes need them.

A fresh checkout has no compiled kernels: the first reset and step compile the fused core (about 90 s on one
core of the reference machine), and every process that starts before the cache is written (each test worker,
each CLI a test launches, each Ray trial) compiles it again. ``make test`` runs this first, so the suite's
processes all load the cache instead. The measurements observation's state record is a type of its own, so
its kernels compile in a second process beside the first (two cores: about 110 s instead of 140). Warm, it
takes a few seconds. (A config with another ``max_insects`` also has a record type of its own, compiled anew.)

    python -m pipeline.warm_cache
"""

from __future__ import annotations

import subprocess
import sys
import time

import gymnasium as gym
import numpy as np

PARTS = {"main": ("features", "state", "pixels"), "measurements": ("measurements",)}


def warm(part: str = "main") -> float:
    """Run a few steps through each kernel family of ``part``: the env in its observation modes and (main) the
    servo with both trackers, the oracle and the reachability bound. Returns the seconds it took."""
    import envs  # noqa: F401  (registers the ids)
    from pipeline.agent_specs import parse_agents
    from pipeline.evaluation import evaluate_agent

    start = time.perf_counter()
    for mode in PARTS[part]:
        env = gym.make("AmphibianHuntForage-v1", obs_mode=mode)
        env.reset(seed=0)
        for _ in range(3):
            env.step(np.zeros(env.action_space.shape, env.action_space.dtype))
        env.close()
    if part == "main":
        for spec in parse_agents("servo,servo:imm+value,oracle"):
            evaluate_agent(spec, "AmphibianHuntForage-v1", 1, 0)
    return time.perf_counter() - start


def main(argv: list[str]) -> int:
    if argv[:1] == ["--part"]:
        if len(argv) != 2 or argv[1] not in PARTS:
            print(f"pipeline.warm_cache: --part takes one of {sorted(PARTS)}", file=sys.stderr)
            return 2
        warm(argv[1])
        return 0
    if argv:
        print("usage: python -m pipeline.warm_cache", file=sys.stderr)
        return 2
    start = time.perf_counter()
    other = subprocess.Popen([sys.executable, "-m", "pipeline.warm_cache", "--part", "measurements"])
    warm("main")
    if other.wait() != 0:
        print("pipeline.warm_cache: the measurements part failed", file=sys.stderr)
        return 1
    print(f"numba kernels compiled or loaded in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

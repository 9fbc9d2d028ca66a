"""Env speed: AmphibianHunt-v1 against gymnasium's MuJoCo Reacher-v5, in one process.

Both simulate 0.02 s per step (Reacher-v5: 2 MuJoCo steps of 0.01 s) with pre-sampled actions and the
registered wrappers of `gymnasium.make`. Prints single-env steps/s for both, and the native vector env at
1024 envs against a SyncVectorEnv of 16 Reacher-v5 (total env-steps/s), with the ratios. Targets (issue 4):
single env >= 1.5x Reacher-v5; native vector env >= 10x the Reacher SyncVectorEnv. Runs alternate and the best
of several repeats counts, since this machine is noisy. Run: `.venv/bin/python benchmarks/bench_env.py`.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers AmphibianHunt-v1)


def steps_per_s(env, actions: np.ndarray, vector: bool = False) -> float:
    env.reset(seed=0)
    t = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if not vector and (term or trunc):
            env.reset()
    n = len(actions) * (env.num_envs if vector else 1)
    return n / (time.perf_counter() - t)


def main(repeats: int = 5) -> None:
    rng = np.random.default_rng(0)
    hunt = gym.make("AmphibianHunt-v1")
    reacher = gym.make("Reacher-v5")
    a_h = rng.uniform(-1, 1, (4000, 7)).astype(np.float32)
    a_r = rng.uniform(-1, 1, (4000, 2)).astype(np.float32)
    vh = gym.make_vec("AmphibianHunt-v1", num_envs=1024, vectorization_mode="vector_entry_point")
    vr = gym.make_vec("Reacher-v5", num_envs=16, vectorization_mode="sync")
    va_h = rng.uniform(-1, 1, (60, 1024, 7)).astype(np.float32)
    va_r = rng.uniform(-1, 1, (500, 16, 2)).astype(np.float32)
    steps_per_s(hunt, a_h[:200])  # compile and warm up
    steps_per_s(vh, va_h[:3], vector=True)
    best = {"hunt": 0.0, "reacher": 0.0, "hunt_vec": 0.0, "reacher_sync": 0.0}
    for _ in range(repeats):
        best["hunt"] = max(best["hunt"], steps_per_s(hunt, a_h))
        best["reacher"] = max(best["reacher"], steps_per_s(reacher, a_r))
        best["hunt_vec"] = max(best["hunt_vec"], steps_per_s(vh, va_h, vector=True))
        best["reacher_sync"] = max(best["reacher_sync"], steps_per_s(vr, va_r, vector=True))
    print(f"{'env':44s} {'steps/s':>12s}")
    print(f"{'AmphibianHunt-v1, single env':44s} {best['hunt']:12,.0f}")
    print(f"{'Reacher-v5, single env':44s} {best['reacher']:12,.0f}")
    print(f"{'AmphibianHunt-v1 native vector env, 1024':44s} {best['hunt_vec']:12,.0f}")
    print(f"{'Reacher-v5 SyncVectorEnv, 16':44s} {best['reacher_sync']:12,.0f}")
    print(f"ratio single: {best['hunt'] / best['reacher']:.2f} (target >= 1.5); "
          f"ratio vector: {best['hunt_vec'] / best['reacher_sync']:.1f} (target >= 10)")


if __name__ == "__main__":
    main()

"""Forward-dynamics speed: the generated Lagrange-Euler kernels against MuJoCo's mj_forward.

Prints, in one run: us per forward-dynamics evaluation (D, C qd, g and the solve) for one state called
from Python and per state for a batch of 4096, next to mj_forward called from Python on the MJCF model
generated from the same parameters, and the ratios. Targets: single state no slower than
mj_forward from Python; batched at most 0.3 us per state.
Run: `.venv/bin/python benchmarks/bench_dynamics.py` (or `make bench`).
"""

from __future__ import annotations

import platform

import mujoco
import numpy as np
from timing import best_of

from envs.creature import CreatureModel
from envs.creature.mjcf import creature_mjcf


def main() -> None:
    model = CreatureModel()
    rng = np.random.default_rng(0)
    B = 4096
    Q = rng.uniform(model.q_lower, model.q_upper, (B, 7))
    QD = rng.normal(size=(B, 7))
    TAU = rng.normal(scale=0.01, size=(B, 7))
    q, qd, tau = Q[0].copy(), QD[0].copy(), TAU[0].copy()

    single = best_of(lambda: model.forward_dynamics(q, qd, tau), 20000)
    batch = best_of(lambda: model.forward_dynamics(Q, QD, TAU), 50) / B

    mj = mujoco.MjModel.from_xml_string(creature_mjcf(model.params))
    data = mujoco.MjData(mj)
    data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, qd, tau
    mj_single = best_of(lambda: mujoco.mj_forward(mj, data), 20000)
    # same state, same answer (a benchmark of the wrong thing would be worthless)
    assert np.allclose(data.qacc, model.forward_dynamics(q, qd, tau), rtol=1e-6, atol=1e-9)

    print(f"machine: {platform.processor() or platform.machine()}, numpy {np.__version__}, "
          f"mujoco {mujoco.__version__}")
    print(f"{'forward dynamics':40s} {'us/state':>10s}")
    print(f"{'CreatureModel, one state from Python':40s} {single * 1e6:10.3f}")
    print(f"{'CreatureModel, batch of 4096':40s} {batch * 1e6:10.3f}")
    print(f"{'MuJoCo mj_forward, one state from Python':40s} {mj_single * 1e6:10.3f}")
    print(f"ratio single / mj_forward: {single / mj_single:.2f}  (target <= 1.00)")
    print(f"ratio batch / mj_forward:  {batch / mj_single:.3f}  (batch target <= 0.3 us: "
          f"{'met' if batch <= 0.3e-6 else 'NOT met'})")


if __name__ == "__main__":
    main()

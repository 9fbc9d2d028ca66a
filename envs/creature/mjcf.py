"""An MJCF (MuJoCo XML) model of any DH table, built from the same parameters: the cross-check.

MuJoCo needs mass on every body that moves, while a DH chain may have massless links. So the rows are
grouped into one MuJoCo body per mass point (the rows up to and including that mass's frame). Joints
inside one body compound in order, each defined at the reference pose q = 0 in the body's frame: MuJoCo's
kinematics is then the body-frame product of exponentials T(q) = T(0) e^[B1]q1 ... e^[Bk]qk, which equals
the DH product exactly. Only rigid-body terms are modelled (no water); joint limits on request (MuJoCo's
own soft limit constraints, `limits`), for the speed comparison at equal accuracy (benchmarks/bench_env.py).
"""

from __future__ import annotations

import numpy as np

from .dh import DHTable, frame_transforms
from .params import CreatureParams
from .table import CREATURE_DH


def _fmt(values: np.ndarray) -> str:
    return " ".join(f"{v:.17g}" for v in np.asarray(values, dtype=float).ravel())


def _range(limits: tuple[np.ndarray, np.ndarray] | None, k: int) -> str:
    if limits is None:
        return ""
    return f' limited="true" range="{float(limits[0][k]):.17g} {float(limits[1][k]):.17g}"'


def _quat(R: np.ndarray) -> np.ndarray:
    import mujoco  # only the MJCF export needs it: `import envs` stays free of mujoco

    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R, dtype=float).reshape(9))
    return quat


def dh_to_mjcf(
    table: DHTable,
    params: dict[str, float],
    armature: np.ndarray | None = None,
    timestep: float = 0.002,
    damping: np.ndarray | None = None,
    limits: tuple[np.ndarray, np.ndarray] | None = None,
    integrator: str = "RK4",
) -> str:
    """MJCF text for ``table``; ``params`` must hold every named length, mass, inertia and gravity.
    ``limits`` (lower, upper) per coordinate makes every joint limited (None: unlimited); ``integrator`` is
    MuJoCo's option (RK4, Euler, implicit, implicitfast)."""
    if integrator not in ("RK4", "Euler", "implicit", "implicitfast"):
        raise ValueError(f"integrator must be one of RK4, Euler, implicit, implicitfast, got {integrator!r}")
    armature = np.zeros(table.n_dof) if armature is None else np.asarray(armature, dtype=float)
    damping = np.zeros(table.n_dof) if damping is None else np.asarray(damping, dtype=float)
    masses = sorted(table.masses, key=lambda mp: mp.frame)
    if not masses or masses[-1].frame != table.n_frames:
        raise ValueError("dh_to_mjcf needs a mass point on the last DH frame")
    home = frame_transforms(table, np.zeros(table.n_dof), params)  # ^0A_i at q = 0, i = 1..n
    frames = [np.eye(4), *home]  # frames[i] = ^0A_i, frames[0] = base
    coord = {row: k for k, row in enumerate(table.moving)}  # 0-based row -> coordinate index
    lines: list[str] = []
    parent, first_row = frames[0], 0
    for depth, mp in enumerate(masses, start=1):
        T = frames[mp.frame]
        rel = np.linalg.inv(parent) @ T
        pad = "  " * (depth + 1)
        quat = _fmt(_quat(rel[:3, :3]))
        lines.append(f'{pad}<body name="{mp.mass}" pos="{_fmt(rel[:3, 3])}" quat="{quat}">')
        Tinv = np.linalg.inv(T)
        for row in range(first_row, mp.frame):
            jt = table.joints[row]
            if jt.kind == "F":
                continue
            F = Tinv @ frames[row]  # frame of the joint's axis (z of frame row-1), in this body
            jtype = "hinge" if jt.kind == "R" else "slide"
            lines.append(f'{pad}  <joint name="{jt.name}" type="{jtype}" pos="{_fmt(F[:3, 3])}" '
                         f'axis="{_fmt(F[:3, 2])}" armature="{armature[coord[row]]:.17g}" '
                         f'damping="{damping[coord[row]]:.17g}"{_range(limits, coord[row])}/>')
        m, inertia = params[mp.mass], params[mp.inertia]
        lines.append(f'{pad}  <inertial pos="0 0 0" mass="{m:.17g}" diaginertia="{_fmt([inertia] * 3)}"/>')
        parent, first_row = T, mp.frame
    for depth in range(len(masses), 0, -1):
        lines.append(f"{'  ' * (depth + 1)}</body>")
    body = "\n".join(lines)
    return f"""<mujoco model="dh_chain">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="{timestep}" gravity="0 0 {-params['gravity']:.17g}" integrator="{integrator}">
    <flag contact="disable"/>
  </option>
  <worldbody>
{body}
  </worldbody>
</mujoco>
"""


def creature_mjcf(params: CreatureParams | None = None, timestep: float = 0.002, limits: bool = False,
                  integrator: str = "RK4") -> str:
    """MJCF of the creature's rigid body (armature with the body's added mass, and joint damping, included;
    buoyancy and drag left out; the joint limits q_lower, q_upper with ``limits``)."""
    params = params or CreatureParams()
    values = {"m1": params.m1, "m2": params.m2, "I1": params.I1, "I2": params.I2, "a4": params.a4,
              "gravity": params.gravity}
    bounds = (np.asarray(params.q_lower), np.asarray(params.q_upper)) if limits else None
    return dh_to_mjcf(CREATURE_DH, values, params.armature_vector(), timestep, np.asarray(params.joint_damping),
                      bounds, integrator)

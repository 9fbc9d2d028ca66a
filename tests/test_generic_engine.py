"""The DH engine on a robot with a textbook answer: a planar two-link arm with point masses."""

import numpy as np
import sympy as sp
from reference_dynamics import ReferenceDynamics

from envs.creature.dh import DHJoint, DHTable, MassPoint
from envs.creature.mjcf import dh_to_mjcf
from envs.creature.symbolic import derive

ARM = DHTable(
    joints=(DHJoint("R", alpha_deg=0, a="l1", name="t1"), DHJoint("R", alpha_deg=0, a="l2", name="t2")),
    masses=(MassPoint(1, "m1", "I1"), MassPoint(2, "m2", "I2")),
    parameters=("m1", "m2", "I1", "I2", "l1", "l2", "gravity"),
)
P = {"m1": 1.3, "m2": 0.7, "I1": 0.0, "I2": 0.0, "l1": 0.5, "l2": 0.4, "gravity": 9.81}


def textbook(t2: float) -> np.ndarray:
    m1, m2, l1, l2 = P["m1"], P["m2"], P["l1"], P["l2"]
    d11 = m1 * l1**2 + m2 * (l1**2 + l2**2 + 2 * l1 * l2 * np.cos(t2))
    d12 = m2 * (l2**2 + l1 * l2 * np.cos(t2))
    return np.array([[d11, d12], [d12, m2 * l2**2]])


def test_symbolic_engine_gives_textbook_mass_matrix():
    s = derive(ARM)
    t1, t2 = s.q
    l1, l2, m2, I2 = (s.params[k] for k in ("l1", "l2", "m2", "I2"))
    assert sp.simplify(s.D[1, 0] - (m2 * (l2**2 + l1 * l2 * sp.cos(t2)) + I2)) == 0
    # z is the rotation axis, gravity along -z: the planar arm feels none
    assert s.g == sp.zeros(2, 1)


def test_reference_and_mujoco_agree_with_textbook():
    import mujoco

    ref = ReferenceDynamics(ARM, P)
    m = mujoco.MjModel.from_xml_string(dh_to_mjcf(ARM, {**P, "I1": 1e-9, "I2": 1e-9}))
    d = mujoco.MjData(m)
    M = np.zeros((2, 2))
    for t in np.linspace(-3, 3, 7):
        q = np.array([0.3, t])
        np.testing.assert_allclose(ref.mass_matrix(q), textbook(t), rtol=1e-12)
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        np.testing.assert_allclose(M, textbook(t), rtol=1e-6)

"""The creature as data: the seed report's DH table, its joints and named configurations.

World/base frame 0: z up (against gravity), x and y horizontal. The report's MATLAB appendix gives

    alpha = [-90, -90, 0, 0, 90, -90, 90, 0] deg      a = [0, 0, 0, a4, 0, 0, 0, 0]
    d     = [q1, q2, q3, 0, 0, q6, 0, q8]              theta = [90, -90, 0, 0, q5, 0, q7, 0] deg

with a4 = 10 cm (0.10 m here). Row 4 is a fixed offset from the body centre (frame 3) up to the first tongue
joint, so the creature has 7 coordinates q = (q1, q2, q3, q5, q6, q7, q8). The resulting tip position is
(report's closed form, SI units)::

    x = -q2 - q6 cos(q5) - q8 cos(q5 + q7)
    y =  q3
    z =  q1 + a4 + q6 sin(q5) + q8 sin(q5 + q7)

The body only translates (its frame keeps x3 = world z); the tongue is a planar R-P-R-P chain in the
world x-z plane that swings about the world y axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dh import DHJoint, DHTable, MassPoint

CREATURE_DH = DHTable(
    joints=(
        DHJoint("P", alpha_deg=-90, theta_deg=90, name="q1"),  # body heave: world z of the body centre
        DHJoint("P", alpha_deg=-90, theta_deg=-90, name="q2"),  # body surge: body x = -q2
        DHJoint("P", alpha_deg=0, theta_deg=0, name="q3"),  # body sway: body y = q3
        DHJoint("F", alpha_deg=0, a="a4", name="q4"),  # fixed: body centre -> first tongue joint
        DHJoint("R", alpha_deg=90, name="q5"),  # jaw pitch about world y
        DHJoint("P", alpha_deg=-90, name="q6"),  # jaw extension along the jaw
        DHJoint("R", alpha_deg=90, name="q7"),  # tongue pitch relative to the jaw
        DHJoint("P", alpha_deg=0, name="q8"),  # tongue length (assumption 3: at most 15 cm)
    ),
    masses=(
        MassPoint(frame=3, mass="m1", inertia="I1"),  # body, at its geometric centre
        MassPoint(frame=8, mass="m2", inertia="I2"),  # sticky tongue tip
    ),
    parameters=("m1", "m2", "I1", "I2", "a4", "gravity"),
)


@dataclass(frozen=True)
class JointInfo:
    """Name, DH symbol, unit, meaning and default limits of one generalized coordinate."""

    name: str
    symbol: str
    kind: str
    unit: str
    meaning: str
    lower: float
    upper: float


JOINTS: tuple[JointInfo, ...] = (
    JointInfo("body_heave", "q1", "P", "m", "world z of the body centre (water surface at z = 0)",
              -0.50, -0.12),
    JointInfo("body_surge", "q2", "P", "m", "body position along world -x (body x = -q2)", -1.0, 1.0),
    JointInfo("body_sway", "q3", "P", "m", "body position along world y", -1.0, 1.0),
    JointInfo("jaw_pitch", "q5", "R", "rad",
              "jaw elevation in the x-z plane: 0 points along -x, pi/2 straight up", 0.0, np.pi),
    JointInfo("jaw_extension", "q6", "P", "m", "jaw protrusion along the jaw axis", 0.0, 0.03),
    JointInfo("tongue_pitch", "q7", "R", "rad", "tongue angle relative to the jaw", -np.pi / 2,
              np.pi / 2),
    JointInfo("tongue_length", "q8", "P", "m", "tongue extension (assumption 3: 15 cm at most)",
              0.0, 0.15),
)

JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in JOINTS)
Q_LOWER = np.array([j.lower for j in JOINTS])
Q_UPPER = np.array([j.upper for j in JOINTS])

# Named configurations (like Robotics Toolbox's qz/qr): body 25 cm deep, jaw and tongue up.
Q_REST = np.array([-0.25, 0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0])  # tongue retracted, pointing up
Q_STRIKE = np.array([-0.25, 0.0, 0.0, np.pi / 2, 0.02, 0.0, 0.15])  # tongue fully out, straight up
Q_AIM_LEFT = np.array([-0.25, 0.0, 0.0, 2 * np.pi / 3, 0.01, -np.pi / 6, 0.10])

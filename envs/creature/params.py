"""Physical parameters of the creature and its water, in SI units.

Frog-sized defaults (a ~10 cm, 100 g frog):

* body: m1 = 0.10 kg, a sphere of radius 4 cm, so I1 = 2/5 m1 r^2 = 6.4e-5 kg m^2;
* tongue tip: m2 = 2 g, a sphere of radius 5 mm, I2 = 2/5 m2 r^2 = 2.0e-8 kg m^2;
* a4 = 0.10 m from the body centre up to the first tongue joint (the report's 10 cm);
* armature: reflected actuator (muscle) inertia on each coordinate's diagonal of D, kg or kg m^2.
  The report's mass model alone has a singular D whenever q7 = 0 (q6 and q8 then slide along one line
  and no mass tells them apart); a small armature on q6/q8 (5 % of m2) makes D positive definite
  everywhere. `seed_report_model()` sets it to zero.

Water (separate terms, each with its own parameters; all zero in `seed_report_model()`):

* buoyancy on the body: rho_w * body_volume * gravity, upward, at the body centre. The default body
  volume makes the frog 5 % denser than water, so it sinks slowly;
* drag on each mass point, opposing its world velocity v: F = -(b_lin v + b_quad |v| v). Linear from
  Stokes-like skin friction, quadratic 1/2 rho Cd A with Cd = 0.47 (sphere): body 1.18 N s^2/m^2,
  tip 0.0185 N s^2/m^2.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from .table import JOINT_NAMES, Q_LOWER, Q_UPPER

N_DOF = len(JOINT_NAMES)


@dataclass(frozen=True)
class CreatureParams:
    """All numbers of one creature model. Use ``dataclasses.replace`` (or `.replace`) to vary them."""

    m1: float = 0.10  # body mass, kg
    m2: float = 0.002  # tongue-tip mass, kg
    I1: float = 6.4e-5  # body rotational inertia (isotropic), kg m^2
    I2: float = 2.0e-8  # tongue-tip rotational inertia (isotropic), kg m^2
    a4: float = 0.10  # body centre to first tongue joint, m
    gravity: float = 9.81  # m/s^2, along world -z
    # diagonal armature per coordinate (q1 q2 q3 q5 q6 q7 q8): kg for prismatic, kg m^2 for revolute
    armature: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0e-6, 1.0e-4, 1.0e-7, 1.0e-4)
    q_lower: tuple[float, ...] = tuple(Q_LOWER.tolist())
    q_upper: tuple[float, ...] = tuple(Q_UPPER.tolist())
    water_density: float = 1000.0  # kg/m^3 (0 disables buoyancy)
    body_volume: float = 0.10 / 1050.0  # m^3
    body_drag_linear: float = 0.02  # N s/m
    body_drag_quadratic: float = 1.18  # N s^2/m^2
    tip_drag_linear: float = 1.0e-3  # N s/m
    tip_drag_quadratic: float = 0.0185  # N s^2/m^2

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            arr = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"CreatureParams.{f.name} must be finite, got {value!r}")
        for name in ("m1", "m2"):
            if getattr(self, name) <= 0:
                raise ValueError(f"CreatureParams.{name} (a mass) must be > 0, got {getattr(self, name)}")
        for name in ("I1", "I2", "gravity", "water_density", "body_volume", "body_drag_linear",
                     "body_drag_quadratic", "tip_drag_linear", "tip_drag_quadratic"):
            if getattr(self, name) < 0:
                raise ValueError(f"CreatureParams.{name} must be >= 0, got {getattr(self, name)}")
        if self.a4 < 0:
            raise ValueError(f"CreatureParams.a4 must be >= 0, got {self.a4}")
        for name in ("armature", "q_lower", "q_upper"):
            if len(getattr(self, name)) != N_DOF:
                raise ValueError(f"CreatureParams.{name} needs {N_DOF} entries, "
                                 f"got {len(getattr(self, name))}")
        if min(self.armature) < 0:
            raise ValueError(f"CreatureParams.armature must be >= 0, got {self.armature}")
        bad = [n for n, lo, hi in zip(JOINT_NAMES, self.q_lower, self.q_upper, strict=True) if lo >= hi]
        if bad:
            raise ValueError(f"CreatureParams.q_lower must be below q_upper for {', '.join(bad)}")

    def replace(self, **changes: object) -> CreatureParams:
        return replace(self, **changes)

    @property
    def buoyancy_force(self) -> float:
        """Upward force on the body, N."""
        return self.water_density * self.body_volume * self.gravity

    def rigid_vector(self) -> np.ndarray:
        """Parameters in the order of the generated kernels: (m1, m2, I1, I2, a4, gravity)."""
        return np.array([self.m1, self.m2, self.I1, self.I2, self.a4, self.gravity], dtype=float)

    def water_arrays(self) -> np.ndarray:
        """(3, n_masses): rows buoyancy force (N, upward), linear and quadratic drag of each mass."""
        return np.array([
            [self.buoyancy_force, 0.0],
            [self.body_drag_linear, self.tip_drag_linear],
            [self.body_drag_quadratic, self.tip_drag_quadratic],
        ], dtype=float)

    @property
    def has_water(self) -> bool:
        return bool(np.any(self.water_arrays() != 0.0))


def seed_report_params() -> CreatureParams:
    """The report's model: two point masses, no armature, no water."""
    return CreatureParams(
        armature=(0.0,) * N_DOF, water_density=0.0, body_drag_linear=0.0, body_drag_quadratic=0.0,
        tip_drag_linear=0.0, tip_drag_quadratic=0.0,
    )


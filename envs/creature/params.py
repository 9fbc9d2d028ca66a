"""Physical parameters of the creature and its water, in SI units.

Frog-sized defaults (a ~10 cm, 100 g frog). Each mass point is a sphere, and one radius per sphere gives its
buoyant volume, its drag area and its rotational inertia:

* body: m1 = 0.10 kg at 1050 kg/m^3 (a frog is a little denser than water and sinks slowly), so its radius
  is r1 = (3 m1 / (4 pi 1050))^(1/3) = 2.84 cm and I1 = 2/5 m1 r1^2;
* tongue tip: m2 = 2 g of wet tissue and mucus at 1100 kg/m^3, r2 = 7.57 mm, I2 = 2/5 m2 r2^2;
* a4 = 0.10 m from the body centre up to the first tongue joint (the report's 10 cm);
* joint damping: the muscles' force-velocity slope, b = F_max / v_max per coordinate (Hill's relation made
  linear), so no joint outruns its muscle's top speed;
* armature: reflected actuator (muscle) inertia on each coordinate's diagonal of D, kg or kg m^2. The
  report's mass model alone has a singular D everywhere (see `docs/model.md`); a small armature on the
  jaw and tongue coordinates makes D positive definite. `seed_report_model()` sets it to zero.

Water (all zero in `seed_report_model()`), each term from the sphere's radius r and the water's
density rho = 1000 kg/m^3 and viscosity mu = 1.0e-3 Pa s (20 C), scaled by the fraction of the sphere under
water (`envs.creature.water`: the tip breaks the surface, the body never does):

* buoyancy rho V g upward, V = 4/3 pi r^3;
* drag opposing the point's world velocity v: F = -(b_lin v + b_quad |v| v), b_lin = 6 pi mu r (Stokes),
  b_quad = 1/2 rho C_d pi r^2 with C_d = 0.47 (a sphere at Reynolds numbers 1e3-1e5);
* added mass of the body, C_a rho V with C_a = 1/2 (a sphere), on its three translations: the water the
  body pushes aside moves with it. It adds to the armature of q1, q2, q3 (the body never rotates and never
  leaves the water, so the term is a constant diagonal of D). The tip's added mass is left out: it would
  change with the submerged fraction, and its momentum exchange at the surface is not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from .table import JOINT_NAMES, Q_LOWER, Q_UPPER

N_DOF = len(JOINT_NAMES)
BODY_DENSITY = 1050.0  # kg/m^3, frog tissue (slightly denser than water)
TIP_DENSITY = 1100.0  # kg/m^3, tongue tissue with its mucus


def sphere_radius(mass: float, density: float) -> float:
    """Radius of a sphere of ``mass`` kg at ``density`` kg/m^3, m."""
    return (3.0 * mass / (4.0 * math.pi * density)) ** (1.0 / 3.0)


@dataclass(frozen=True)
class CreatureParams:
    """All numbers of one creature model. Use ``dataclasses.replace`` (or `.replace`) to vary them."""

    m1: float = 0.10  # body mass, kg
    m2: float = 0.002  # tongue-tip mass, kg
    body_radius: float = sphere_radius(0.10, BODY_DENSITY)  # m: volume, drag area and inertia of the body
    tip_radius: float = sphere_radius(0.002, TIP_DENSITY)  # m: the same for the tip
    a4: float = 0.10  # body centre to first tongue joint, m
    gravity: float = 9.81  # m/s^2, along world -z
    # diagonal armature per coordinate (q1 q2 q3 q5 q6 q7 q8): kg for prismatic, kg m^2 for revolute
    armature: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0e-6, 1.0e-4, 1.0e-7, 1.0e-4)
    # joint damping per coordinate, N s/m or N m s/rad: the muscles' force-velocity slope (Hill's relation
    # made linear, b = F_max / v_max), with the env's actuator limits and top speeds (envs/hunt/config.py):
    # jaw pitch 0.02 N m / 10 rad/s, jaw extension 0.05 N / 0.5 m/s, tongue pitch 0.005 N m / 10 rad/s,
    # tongue 0.2 N / 4 m/s. The body swims against water drag instead (0 here).
    joint_damping: tuple[float, ...] = (0.0, 0.0, 0.0, 2.0e-3, 0.1, 5.0e-4, 0.05)
    q_lower: tuple[float, ...] = tuple(Q_LOWER.tolist())
    q_upper: tuple[float, ...] = tuple(Q_UPPER.tolist())
    water_density: float = 1000.0  # kg/m^3 (0 turns buoyancy, drag and added mass off)
    water_viscosity: float = 1.0e-3  # Pa s, water at 20 C (Stokes drag)
    drag_coefficient: float = 0.47  # C_d of a sphere
    added_mass_coefficient: float = 0.5  # C_a of a sphere

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            arr = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"CreatureParams.{f.name} must be finite, got {value!r}")
        for name in ("m1", "m2"):
            if getattr(self, name) <= 0:
                raise ValueError(f"CreatureParams.{name} (a mass) must be > 0, got {getattr(self, name)}")
        for name in ("body_radius", "tip_radius", "gravity", "water_density", "water_viscosity",
                     "drag_coefficient", "added_mass_coefficient"):
            if getattr(self, name) < 0:
                raise ValueError(f"CreatureParams.{name} must be >= 0, got {getattr(self, name)}")
        if self.a4 < 0:
            raise ValueError(f"CreatureParams.a4 must be >= 0, got {self.a4}")
        for name in ("armature", "joint_damping", "q_lower", "q_upper"):
            if len(getattr(self, name)) != N_DOF:
                raise ValueError(f"CreatureParams.{name} needs {N_DOF} entries, "
                                 f"got {len(getattr(self, name))}")
        for name in ("armature", "joint_damping"):
            if min(getattr(self, name)) < 0:
                raise ValueError(f"CreatureParams.{name} must be >= 0, got {getattr(self, name)}")
        bad = [n for n, lo, hi in zip(JOINT_NAMES, self.q_lower, self.q_upper, strict=True) if lo >= hi]
        if bad:
            raise ValueError(f"CreatureParams.q_lower must be below q_upper for {', '.join(bad)}")

    def replace(self, **changes: object) -> CreatureParams:
        return replace(self, **changes)

    # ---- derived from the radii (one radius per sphere for everything) ----
    @property
    def I1(self) -> float:
        """Body rotational inertia, 2/5 m1 r1^2, kg m^2 (it never enters D: the body only translates)."""
        return 0.4 * self.m1 * self.body_radius**2

    @property
    def I2(self) -> float:
        """Tip rotational inertia, 2/5 m2 r2^2, kg m^2."""
        return 0.4 * self.m2 * self.tip_radius**2

    @property
    def body_volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.body_radius**3

    @property
    def tip_volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.tip_radius**3

    @property
    def buoyancy_force(self) -> float:
        """Upward force on the body (fully under water), N."""
        return self.water_density * self.body_volume * self.gravity

    @property
    def tip_buoyancy_force(self) -> float:
        """Upward force on the tip while it is fully under water, N."""
        return self.water_density * self.tip_volume * self.gravity

    def _drag(self, r: float) -> tuple[float, float]:
        lin = 6.0 * math.pi * self.water_viscosity * r if self.water_density > 0 else 0.0
        return lin, 0.5 * self.water_density * self.drag_coefficient * math.pi * r * r

    @property
    def body_drag_linear(self) -> float:
        """Stokes drag 6 pi mu r1, N s/m."""
        return self._drag(self.body_radius)[0]

    @property
    def body_drag_quadratic(self) -> float:
        """1/2 rho C_d pi r1^2, N s^2/m^2."""
        return self._drag(self.body_radius)[1]

    @property
    def tip_drag_linear(self) -> float:
        return self._drag(self.tip_radius)[0]

    @property
    def tip_drag_quadratic(self) -> float:
        return self._drag(self.tip_radius)[1]

    @property
    def body_added_mass(self) -> float:
        """C_a rho V of the body, kg, on each of its translations q1, q2, q3."""
        return self.added_mass_coefficient * self.water_density * self.body_volume

    def current_mass(self) -> float:
        """(1 + C_a) rho V of the body, kg: the Froude-Krylov and added-mass force of water accelerating at
        dU/dt is this times dU/dt (`envs.world.current`)."""
        return (1.0 + self.added_mass_coefficient) * self.water_density * self.body_volume

    def armature_vector(self) -> np.ndarray:
        """What the kernels add to D's diagonal: the muscles' armature plus the body's added mass."""
        arm = np.array(self.armature, dtype=float)
        arm[:3] += self.body_added_mass
        return arm

    def water_arrays(self) -> np.ndarray:
        """(4, n_masses): rows buoyancy force when fully under water (N, upward), linear and quadratic drag,
        and the sphere radius that sets the submerged fraction."""
        lin1, quad1 = self._drag(self.body_radius)
        lin2, quad2 = self._drag(self.tip_radius)
        return np.array([
            [self.buoyancy_force, self.tip_buoyancy_force],
            [lin1, lin2],
            [quad1, quad2],
            [self.body_radius, self.tip_radius],
        ], dtype=float)

    @property
    def has_water(self) -> bool:
        return bool(np.any(self.water_arrays()[:3] != 0.0))


def seed_report_params() -> CreatureParams:
    """The report's model: two point masses, no armature, no joint damping, no water."""
    return CreatureParams(armature=(0.0,) * N_DOF, joint_damping=(0.0,) * N_DOF, water_density=0.0)

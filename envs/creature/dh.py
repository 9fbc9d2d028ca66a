"""Denavit-Hartenberg robots as data.

A `DHTable` is a list of `DHJoint` rows in the report's convention (Fu, Gonzalez & Lee; standard DH)::

    ^{i-1}A_i = Rot_z(theta_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i)

Each row is revolute (``"R"``: theta_i = q + theta_offset), prismatic (``"P"``: d_i = q + d_offset) or
fixed (``"F"``: no coordinate). Lengths are either numbers (metres) or the name of a model parameter
(``"a4"``), so one table serves any parameter values. Point masses with isotropic rotational inertia sit at
frame origins: ``MassPoint(frame=3, mass="m1", inertia="I1")`` is the report's pseudo-inertia
``J = diag(I/2, I/2, I/2, m)`` in frame 3.

Angles are stored in degrees, like the report's MATLAB, so that multiples of 90 degrees stay exact in both
the symbolic derivation (sympy) and the numeric code (`cosd`/`sind` below).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Length = float | str


@dataclass(frozen=True)
class DHJoint:
    """One DH row. ``kind`` is "R", "P" or "F"; offsets are added to the coordinate."""

    kind: str
    alpha_deg: float
    a: Length = 0.0
    d: Length = 0.0
    theta_deg: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        if self.kind not in ("R", "P", "F"):
            raise ValueError(f"DHJoint.kind must be 'R', 'P' or 'F', got {self.kind!r}")


@dataclass(frozen=True)
class MassPoint:
    """A point mass with isotropic rotational inertia at the origin of DH frame ``frame`` (1-based)."""

    frame: int
    mass: str
    inertia: str


@dataclass(frozen=True)
class DHTable:
    """A serial chain: DH rows, the point masses on it, and the names of its numeric parameters."""

    joints: tuple[DHJoint, ...]
    masses: tuple[MassPoint, ...]
    parameters: tuple[str, ...] = field(default=())

    @property
    def n_frames(self) -> int:
        return len(self.joints)

    @property
    def moving(self) -> tuple[int, ...]:
        """0-based indices of the rows that carry a coordinate (not fixed)."""
        return tuple(i for i, j in enumerate(self.joints) if j.kind != "F")

    @property
    def n_dof(self) -> int:
        return len(self.moving)


def cosd(deg: float) -> float:
    """cos of an angle in degrees, exact at multiples of 90 (MATLAB's cosd)."""
    r = deg % 360.0
    exact = {0.0: 1.0, 90.0: 0.0, 180.0: -1.0, 270.0: 0.0}
    return exact.get(r, float(np.cos(np.deg2rad(deg))))


def sind(deg: float) -> float:
    """sin of an angle in degrees, exact at multiples of 90 (MATLAB's sind)."""
    r = deg % 360.0
    exact = {0.0: 0.0, 90.0: 1.0, 180.0: 0.0, 270.0: -1.0}
    return exact.get(r, float(np.sin(np.deg2rad(deg))))


def _length(value: Length, params: dict[str, float]) -> float:
    return float(params[value]) if isinstance(value, str) else float(value)


def link_transforms(table: DHTable, q: np.ndarray, params: dict[str, float]) -> np.ndarray:
    """Numeric ``^{i-1}A_i`` for every row: (..., n_frames, 4, 4) for q of shape (..., n_dof)."""
    q = np.asarray(q, dtype=float)
    batch = q.shape[:-1]
    out = np.zeros((*batch, table.n_frames, 4, 4))
    k = 0
    for i, jt in enumerate(table.joints):
        theta = np.full(batch, np.deg2rad(jt.theta_deg))
        d = np.full(batch, _length(jt.d, params))
        if jt.kind == "R":
            theta = theta + q[..., k]
            ct, st = np.cos(theta), np.sin(theta)
        else:
            ct, st = np.full(batch, cosd(jt.theta_deg)), np.full(batch, sind(jt.theta_deg))
        if jt.kind == "P":
            d = d + q[..., k]
        if jt.kind != "F":
            k += 1
        ca, sa = cosd(jt.alpha_deg), sind(jt.alpha_deg)
        a = _length(jt.a, params)
        m = out[..., i, :, :]
        m[..., 0, 0], m[..., 0, 1], m[..., 0, 2], m[..., 0, 3] = ct, -ca * st, sa * st, a * ct
        m[..., 1, 0], m[..., 1, 1], m[..., 1, 2], m[..., 1, 3] = st, ca * ct, -sa * ct, a * st
        m[..., 2, 1], m[..., 2, 2], m[..., 2, 3] = sa, ca, d
        m[..., 3, 3] = 1.0
    return out


def frame_transforms(table: DHTable, q: np.ndarray, params: dict[str, float]) -> np.ndarray:
    """Numeric ``^0A_i`` for i = 1..n: (..., n_frames, 4, 4)."""
    links = link_transforms(table, q, params)
    out = np.empty_like(links)
    acc = np.broadcast_to(np.eye(4), links.shape[:-3] + (4, 4))
    for i in range(table.n_frames):
        acc = acc @ links[..., i, :, :]
        out[..., i, :, :] = acc
    return out

"""How much of a spherical mass point is under water (the surface is z = 0), and its buoyancy potential.

A sphere of radius r centred at height z has the submerged depth h = clip(r - z, 0, 2r) and the submerged
volume fraction f = h^2 (3r - h) / (4 r^3): 0 above the water, 1 below, smooth (C^1) through the surface, so
the integrator meets no jump when the tongue tip breaks the surface. Buoyancy and drag of the point scale
with f. The buoyancy B f(z) has the potential -B G(z) with dG/dz = f: G(z) = z below (z <= -r), a cubic
through the surface, and 0 above. A radius of 0 means a point that is always fully under water.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def submerged_fraction(z, r):
    """Fraction of the sphere's volume below the surface."""
    if r <= 0.0:
        return 1.0
    h = min(max(r - z, 0.0), 2.0 * r)
    return h * h * (3.0 * r - h) / (4.0 * r * r * r)


@numba.njit(cache=True)
def submerged_height(z, r):
    """G(z) = integral of `submerged_fraction` dz, with G = z deep under water: buoyancy's potential is -B G."""
    if r <= 0.0 or z <= -r:
        return z
    h = min(max(r - z, 0.0), 2.0 * r)
    return -(r * h * h * h - 0.25 * h * h * h * h) / (4.0 * r * r * r)

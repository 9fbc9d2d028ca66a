"""Water currents on the body (the ladder's current tier): a surge, a swing and eddies.

The water around the creature moves uniformly at u(t) (world frame, m/s), and the drag on each mass point
acts on its velocity relative to the water, v_b - u (`envs.creature.codegen.water_force_expr`'s ``flow``).
Buoyancy is unchanged; the insects fly in air and do not feel it. Three parts, each drawn at reset:

* a **surge** (a step): the water starts to flow at ``current_surge`` m/s, horizontally in a direction
  uniform in [0, 2 pi), at an onset time uniform in `SURGE_ONSET` s (a gust over a pond, a release upstream),
  rising over `SURGE_RAMP` s as 1/2 (1 - cos(pi s)) (water does not jump: a step would kick the body);
* a **swing** (periodic): the orbital motion under swell of period ``current_period``, a circle of speed
  ``current_swing`` m/s in the vertical plane of a direction uniform in [0, 2 pi), at a uniform phase (deep-
  water waves: the orbits are circles, Lamb 1932 art. 229);
* **eddies** (noisy): `N_EDDIES` random-phase sinusoids along isotropic random directions, at frequencies
  uniform in `EDDY_BAND` Hz, whose sum has the rms speed ``current_eddies`` m/s per component (a band-limited
  turbulence of that intensity, the random-phase synthesis of Shinozuka & Deodatis 1991).

Besides the drag, unsteady water pushes the body with the pressure gradient that accelerates it, the
Froude-Krylov force rho V dU/dt, and with the added mass's share, C_a rho V dU/dt (a sphere in a uniform
accelerating flow; Morison et al. 1950): `current_now` gives dU/dt too, and the env applies
(1 + C_a) rho V dU/dt at the body's centre (`HuntConfig`'s creature; the 2 g tip's share, 2 % of it, is left
out). The current and its acceleration are held over each 20 ms control period (evaluated at its start):
its highest frequency, 2 Hz, is 25 times below the control rate, and the convergence test re-integrates
each step with the same held water velocity and force.

An episode's current is a (`CURRENT_ROWS`, 8) array: row 0 the surge (u_x, u_y, u_z, onset, 0, 0, 0, 0),
rows 1.. each (a_x, a_y, a_z, b_x, b_y, b_z, omega, phi), u_i(t) = a cos(omega t + phi) + b sin(omega t + phi).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .params import WorldParams

N_EDDIES = 4  # random-phase sinusoids in the eddies
CURRENT_ROWS = 2 + N_EDDIES  # the surge, the swing, the eddies
SURGE_ONSET = (1.0, 10.0)  # s: when the surge starts (hard episodes last 30 s)
SURGE_RAMP = 1.0  # s: the surge's rise time
EDDY_BAND = (0.2, 2.0)  # Hz: the eddies' frequencies (eddies of a few cm to dm passing at cm/s to dm/s)


def spawn_current(rng: np.random.Generator, world: WorldParams) -> np.ndarray:
    """One episode's current (`CURRENT_ROWS`, 8). Draws, in order: the surge's direction and onset, the
    swing's direction and phase, then each eddy's direction (3 normals), frequency and phase. Without a
    current: zeros, no draw."""
    out = np.zeros((CURRENT_ROWS, 8))
    if not world.current:
        return out
    heading = rng.uniform(0.0, 2.0 * np.pi)
    out[0, :2] = world.current_surge * np.array([math.cos(heading), math.sin(heading)])
    out[0, 3] = rng.uniform(*SURGE_ONSET)
    heading, phase = rng.uniform(0.0, 2.0 * np.pi), rng.uniform(0.0, 2.0 * np.pi)
    s = world.current_swing
    out[1, :2] = s * np.array([math.cos(heading), math.sin(heading)])  # cos: along the swell's direction
    out[1, 5] = s  # sin: up
    out[1, 6], out[1, 7] = 2.0 * np.pi / world.current_period, phase
    # each eddy along an isotropic unit d: <(a d_x cos)^2> summed over N modes = N a^2 / 6 = sigma^2
    amp = world.current_eddies * math.sqrt(6.0 / N_EDDIES)
    for i in range(N_EDDIES):
        d = rng.standard_normal(3)
        d /= max(np.linalg.norm(d), 1e-12)
        out[2 + i, :3] = amp * d
        out[2 + i, 6] = 2.0 * np.pi * rng.uniform(*EDDY_BAND)
        out[2 + i, 7] = rng.uniform(0.0, 2.0 * np.pi)
    return out


@numba.njit(cache=True)
def current_now(current, time, out, accel):
    """The water's velocity u (3,) m/s and acceleration dU/dt (3,) m/s^2 at ``time`` s into the episode, from
    its current (`CURRENT_ROWS`, 8)."""
    x = (time - current[0, 3]) / SURGE_RAMP
    rise, slope = 0.0, 0.0
    if x >= 1.0:
        rise = 1.0
    elif x > 0.0:
        rise = 0.5 * (1.0 - math.cos(math.pi * x))
        slope = 0.5 * math.pi * math.sin(math.pi * x) / SURGE_RAMP
    for j in range(3):
        out[j] = current[0, j] * rise
        accel[j] = current[0, j] * slope
    for i in range(1, current.shape[0]):
        w = current[i, 6]
        c = math.cos(w * time + current[i, 7])
        s = math.sin(w * time + current[i, 7])
        for j in range(3):
            out[j] += current[i, j] * c + current[i, 3 + j] * s
            accel[j] += w * (current[i, 3 + j] * c - current[i, j] * s)


def current_at(current: np.ndarray, time: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`current_now` for one episode's current at one time or an array of times: (u, dU/dt), each (..., 3)."""
    times = np.asarray(time, dtype=float)
    u, a = np.empty((times.size, 3)), np.empty((times.size, 3))
    c = np.ascontiguousarray(current, dtype=np.float64)
    for k, t in enumerate(times.ravel()):
        current_now(c, float(t), u[k], a[k])
    return u.reshape(*times.shape, 3), a.reshape(*times.shape, 3)

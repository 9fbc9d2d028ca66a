"""Insects: seeded spawning, flight (constant velocity, or erratic), walls, and capture by the tongue tip.

State is a batch of K slots per env: ``pos`` (B, K, 3) m, ``vel`` (B, K, 3) m/s, ``alive`` (B, K). Every
random draw comes from the numpy Generator passed in; the draw count does not depend on how many insects an
env gets, so one seed always gives the same insects. The kernels never draw: erratic flight takes its
standard normal draws as an argument (the env draws them with the pixel noise, `envs.hunt.batch`).

Flight (`move_one`, the one kernel the env, the numpy API and the reachability bound all fly insects with):
within a step every insect flies straight at its velocity (so captures can test straight segments), then
bounces off the height band and the walls (or leaves); with ``flight_rate`` > 0 its velocity then takes
one step of an Ornstein-Uhlenbeck process with zero mean, exact at any step dt:

    v' = a v + sigma sqrt(1 - a^2) xi,    a = exp(-flight_rate dt),  xi ~ N(0, 1) per component,

sigma = ``flight_sigma`` for the horizontal components and ``flight_sigma_z`` for the vertical one, the
velocity's stationary standard deviations; its autocorrelation decays as exp(-flight_rate t).

Evasion (`evade_one`, after `move_one`, with ``evade_distance`` > 0): a calm live insect detects a looming
tongue tip when, at the step's end, the tip is within ``evade_distance`` of it and came closer during the
step at ``evade_closing`` m/s or more ((|p - tip0| - |p - tip1|) / dt, p the insect's new position). After
``evade_latency`` (rounded up to whole steps) it takes off: its velocity becomes ``evade_speed`` along a
direction at an angle theta from the direction to the tip (as it is then), theta uniform in [90, 180] deg, at
an azimuth phi around that direction uniform in [0, 360) deg. It flees for ``evade_time``: the velocity keeps
its Ornstein-Uhlenbeck step but reverts to the escape velocity instead of zero,

    v' = a v + (1 - a) v_escape + sigma sqrt(1 - a^2) xi,

(constant at v_escape, bounces aside, without erratic flight), then calms (zero mean again) and can detect
anew. theta and phi come from two more standard normals per insect, u = Phi(xi) (uniform on (0, 1)).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np

from .params import WorldParams

# One world's flight parameters as `move_one` reads them (``F.dt``, ``F.keep``): one record, `flight_record`
FLIGHT = np.dtype([
    ("dt", "f8"),  # s, the step
    ("half_width", "f8"), ("h_lo", "f8"), ("h_hi", "f8"), ("leave", "?"),  # m: walls and height band
    ("erratic", "?"),  # the velocities follow the Ornstein-Uhlenbeck process (flight_rate > 0)
    ("keep", "f8"),  # exp(-flight_rate dt): the velocity kept over one step
    ("kick", "f8"), ("kick_z", "f8"),  # m/s per standard normal: sigma sqrt(1 - keep^2), horizontal and vertical
    # evasion (`evade_one`): on with evade_distance > 0
    ("evasive", "?"), ("evade_distance", "f8"), ("evade_closing", "f8"), ("evade_latency", "f8"),
    ("evade_speed", "f8"), ("evade_time", "f8"),
])

EVADE_NOISE = 2  # standard normals per insect and step for the escape direction (theta, phi), after the OU's 3


def flight_record(world: WorldParams, dt: float) -> np.ndarray:
    """The (1,) `FLIGHT` record of this world's insects, stepped by ``dt`` s."""
    F = np.zeros(1, dtype=FLIGHT)
    F["dt"], F["half_width"], F["leave"] = dt, world.arena_half_width, world.boundary == "leave"
    F["h_lo"], F["h_hi"] = world.insect_height
    rate = world.flight_rate
    F["erratic"] = world.erratic
    F["keep"] = math.exp(-rate * dt)
    spread = math.sqrt(-math.expm1(-2.0 * rate * dt))  # sqrt(1 - keep^2), accurate for small rate dt
    F["kick"], F["kick_z"] = world.flight_sigma * spread, world.flight_sigma_z * spread
    F["evasive"] = world.evasive
    for name in ("evade_distance", "evade_closing", "evade_latency", "evade_speed", "evade_time"):
        F[name] = getattr(world, name)
    return F


class Insects(NamedTuple):
    """One env's insect arrays as `move_one` takes them (views or working copies)."""

    pos: np.ndarray  # (K, 3) m
    vel: np.ndarray  # (K, 3) m/s
    alive: np.ndarray  # (K,) bool or uint8
    lost: np.ndarray  # (K,) bool, out: the insects that left during the step


class Adhesion(NamedTuple):
    """What a touch of the tongue tip must be to catch (`capture_segment`; `WorldParams` names each)."""

    radius: float  # m: the tip within this of the insect's centre (capture_radius)
    stick_speed: float  # m/s: the impact it must strike with (0: any touch)
    stick_time: float  # s: how long it must then stay (0: caught at the touch)


class InsectState(NamedTuple):
    pos: np.ndarray  # (B, K, 3) m
    vel: np.ndarray  # (B, K, 3) m/s
    alive: np.ndarray  # (B, K) bool: in the arena and not yet caught
    n_spawned: np.ndarray  # (B,) int


def spawn(rng: np.random.Generator, world: WorldParams, batch: int) -> InsectState:
    """N insects per env, N uniform in ``world.n_insects``, uniform in the arena box and height band."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    if not (isinstance(batch, int | np.integer) and batch >= 1):
        raise ValueError(f"batch must be an integer >= 1, got {batch!r}")
    K, a = world.max_insects, world.arena_half_width
    lo, hi = world.n_insects
    n = rng.integers(lo, hi + 1, size=batch)
    xy = rng.uniform(-a, a, size=(batch, K, 2))
    z = rng.uniform(*world.insect_height, size=(batch, K, 1))
    speed = rng.uniform(*world.speed, size=(batch, K))
    heading = rng.uniform(0.0, 2 * np.pi, size=(batch, K))
    climb = rng.uniform(-world.climb_speed, world.climb_speed, size=(batch, K))
    alive = np.arange(K)[None, :] < n[:, None]
    pos = np.concatenate([xy, z], axis=-1) * alive[..., None]
    vel = np.stack([speed * np.cos(heading), speed * np.sin(heading), climb], axis=-1) * alive[..., None]
    return InsectState(pos, vel, alive, n)


@numba.njit(cache=True)
def _bounce(p, v, lo, hi):
    if p > hi:
        return 2.0 * hi - p, -v
    if p < lo:
        return 2.0 * lo - p, -v
    return p, v


@numba.njit(cache=True)
def move_one(ins, noise, F):
    """One env: fly its live insects for one step F.dt; bounce in height, bounce or leave at the walls; then,
    with F.erratic, one Ornstein-Uhlenbeck step of each live insect's velocity (module doc).

    ins: `Insects` (pos/vel (K, 3), alive (K,) updated in place; lost (K,) set for insects that left);
    noise (K, >= 3): standard normals for the velocity step, read only with F.erratic; F: a `FLIGHT` record.
    Returns how many insects left.
    """
    pos, vel, alive, lost = ins.pos, ins.vel, ins.alive, ins.lost
    dt, half_width, h_lo, h_hi = F.dt, F.half_width, F.h_lo, F.h_hi
    n_lost = 0
    for k in range(pos.shape[0]):
        lost[k] = False
        if not alive[k]:
            continue
        for i in range(3):
            pos[k, i] += vel[k, i] * dt
        pos[k, 2], vel[k, 2] = _bounce(pos[k, 2], vel[k, 2], h_lo, h_hi)
        if F.leave:
            if abs(pos[k, 0]) > half_width or abs(pos[k, 1]) > half_width:
                alive[k] = False
                lost[k] = True
                n_lost += 1
                continue
        else:
            for i in range(2):
                pos[k, i], vel[k, i] = _bounce(pos[k, i], vel[k, i], -half_width, half_width)
        if F.erratic:
            vel[k, 0] = F.keep * vel[k, 0] + F.kick * noise[k, 0]
            vel[k, 1] = F.keep * vel[k, 1] + F.kick * noise[k, 1]
            vel[k, 2] = F.keep * vel[k, 2] + F.kick_z * noise[k, 2]
    return n_lost


@numba.njit(cache=True)
def _uniform(xi):
    """A standard normal draw mapped to (0, 1) by the normal CDF (uniform if xi is N(0, 1))."""
    return 0.5 * math.erfc(-xi / math.sqrt(2.0))


@numba.njit(cache=True)
def escape_direction(p, tip, u_theta, u_phi, out):
    """Unit vector at theta = pi / 2 (1 + u_theta) from the direction p -> tip, azimuth 2 pi u_phi about it."""
    dx, dy, dz = tip[0] - p[0], tip[1] - p[1], tip[2] - p[2]
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n > 0.0:
        dx, dy, dz = dx / n, dy / n, dz / n
    else:
        dx, dy, dz = 0.0, 0.0, -1.0  # the tip on the insect: the threat from below (the water)
    # e1 = normalize(a x d), a the world axis least along d; e2 = d x e1
    if abs(dz) < 0.9:
        ax, ay, az = 0.0, 0.0, 1.0
    else:
        ax, ay, az = 1.0, 0.0, 0.0
    e1x, e1y, e1z = ay * dz - az * dy, az * dx - ax * dz, ax * dy - ay * dx
    m = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
    e1x, e1y, e1z = e1x / m, e1y / m, e1z / m
    e2x, e2y, e2z = dy * e1z - dz * e1y, dz * e1x - dx * e1z, dx * e1y - dy * e1x
    theta = 0.5 * math.pi * (1.0 + u_theta)
    phi = 2.0 * math.pi * u_phi
    c, s, cp, sp = math.cos(theta), math.sin(theta), math.cos(phi), math.sin(phi)
    out[0] = c * dx + s * (cp * e1x + sp * e2x)
    out[1] = c * dy + s * (cp * e1y + sp * e2y)
    out[2] = c * dz + s * (cp * e1z + sp * e2z)


@numba.njit(cache=True)
def evade_one(pos, vel, alive, alarm, flee, tip0, tip1, noise, F):
    """One env's evasion for one step (module doc), after `move_one` on the same step.

    pos/vel (K, 3), alive (K,): the insects after `move_one` (vel updated in place); alarm (K,) s: 0 calm,
    else the time left until the escape ends (detection sets it to latency + evade_time); flee (K, 3) m/s:
    the escape velocity (0 until takeoff); tip0, tip1 (3,) m: the tongue tip at the step's start and end;
    noise (K, >= 5): standard normals, columns 3 and 4 the escape direction's; F: a `FLIGHT` record.
    Returns how many insects took off this step."""
    dt, eps = F.dt, 1e-9 * F.dt
    n_off = 0
    for k in range(pos.shape[0]):
        if not alive[k]:
            continue
        if alarm[k] > 0.0:
            alarm[k] -= dt
        if alarm[k] <= eps:  # calm, or the escape just ended
            alarm[k] = 0.0
            flee[k, 0] = flee[k, 1] = flee[k, 2] = 0.0
            d0 = math.sqrt((pos[k, 0] - tip0[0]) ** 2 + (pos[k, 1] - tip0[1]) ** 2 + (pos[k, 2] - tip0[2]) ** 2)
            d1 = math.sqrt((pos[k, 0] - tip1[0]) ** 2 + (pos[k, 1] - tip1[1]) ** 2 + (pos[k, 2] - tip1[2]) ** 2)
            if d1 <= F.evade_distance and d0 - d1 >= F.evade_closing * dt:
                alarm[k] = F.evade_latency + F.evade_time
        if alarm[k] <= 0.0:
            continue
        launched = flee[k, 0] != 0.0 or flee[k, 1] != 0.0 or flee[k, 2] != 0.0
        if not launched and alarm[k] <= F.evade_time + eps:  # the latency is over: take off
            escape_direction(pos[k], tip1, _uniform(noise[k, 3]), _uniform(noise[k, 4]), flee[k])
            for i in range(3):
                flee[k, i] *= F.evade_speed
                vel[k, i] = flee[k, i]
            n_off += 1
        elif launched:  # fleeing: move_one's OU step reverts to the escape velocity
            for i in range(3):
                vel[k, i] += (1.0 - F.keep) * flee[k, i]
    return n_off


@numba.njit(cache=True)
def closest_on_segment(pos, vel, t0, t1, tip0, tip1):
    """Smallest distance between an insect at ``pos + vel t`` and a tip going in a straight line from
    ``tip0`` (time t0) to ``tip1`` (time t1): the closest approach of two linear motions over [t0, t1]."""
    r0x = pos[0] + vel[0] * t0 - tip0[0]
    r0y = pos[1] + vel[1] * t0 - tip0[1]
    r0z = pos[2] + vel[2] * t0 - tip0[2]
    span = t1 - t0
    drx = vel[0] * span - (tip1[0] - tip0[0])
    dry = vel[1] * span - (tip1[1] - tip0[1])
    drz = vel[2] * span - (tip1[2] - tip0[2])
    den = drx * drx + dry * dry + drz * drz
    s = 0.0
    if den > 0.0:
        s = min(max(-(r0x * drx + r0y * dry + r0z * drz) / den, 0.0), 1.0)
    return math.sqrt((r0x + s * drx) ** 2 + (r0y + s * dry) ** 2 + (r0z + s * drz) ** 2)


@numba.njit(cache=True)
def impact_speed(vel, t0, t1, tip0, tip1, d, radius):
    """The tip's speed into an insect (flying at ``vel``) that a straight tip segment from t0 to t1 passes at
    closest distance ``d`` <= ``radius``: the relative speed's component along the line of centres where the
    tip first reaches the capture sphere, |v| sqrt(1 - (d / radius)^2) (a head-on hit keeps all of it, a
    glancing touch at the sphere's edge none)."""
    span = t1 - t0
    if span <= 0.0:
        return 0.0
    vx = (tip1[0] - tip0[0]) / span - vel[0]
    vy = (tip1[1] - tip0[1]) / span - vel[1]
    vz = (tip1[2] - tip0[2]) / span - vel[2]
    return math.sqrt(vx * vx + vy * vy + vz * vz) * math.sqrt(max(0.0, 1.0 - (d / radius) ** 2))


@numba.njit(cache=True)
def capture_segment(pos, vel, alive, t0, t1, tip0, tip1, grip, bond, caught):
    """One env: remove the live insects (at ``pos + vel t``) that a straight tip segment from t0 to t1
    catches, marking them in ``caught``. Returns how many. The env calls it on every piece of the integrated
    tip path. ``grip``, an `Adhesion`: a touch is the segment bringing an insect within ``radius``; with
    ``stick_speed`` > 0 only a touch at an `impact_speed` of at least that counts (a slow brush or a glancing
    touch does not hold). With ``stick_time`` > 0 a touch that counts starts a bond (``bond[k]``, s held,
    kept between calls; 0: none) and the insect is caught once the tip has stayed within ``radius`` of it for
    ``stick_time``; a tip that leaves it sooner breaks the bond and the insect flies on."""
    radius, stick_speed, stick_time = grip.radius, grip.stick_speed, grip.stick_time
    n = 0
    for k in range(pos.shape[0]):
        if not alive[k]:
            continue
        if bond[k] > 0.0:  # struck: held while the segment ends within reach of it
            dx = pos[k, 0] + vel[k, 0] * t1 - tip1[0]
            dy = pos[k, 1] + vel[k, 1] * t1 - tip1[1]
            dz = pos[k, 2] + vel[k, 2] * t1 - tip1[2]
            if dx * dx + dy * dy + dz * dz > radius * radius:
                bond[k] = 0.0
                continue
            bond[k] += t1 - t0
            held = bond[k] >= stick_time
        else:
            d = closest_on_segment(pos[k], vel[k], t0, t1, tip0, tip1)
            held = d <= radius and (stick_speed <= 0.0
                                    or impact_speed(vel[k], t0, t1, tip0, tip1, d, radius) >= stick_speed)
            if held and stick_time > 0.0:
                bond[k] = max(t1 - t0, 1e-12)  # the bond starts (counted from this piece)
                held = False
        if held:
            bond[k] = 0.0
            alive[k] = False
            caught[k] = True
            n += 1
    return n


@numba.njit(cache=True)
def capture_one(pos, vel, alive, tip0, tip1, dt, radius, caught, closest):
    """One env: closest tip-insect approach during the step (both in straight lines; call after
    `move_one`), and remove the live insects it brought within ``radius``. Returns how many."""
    n = 0
    for k in range(pos.shape[0]):
        closest[k] = closest_on_segment(pos[k], vel[k], -dt, 0.0, tip0, tip1)
        caught[k] = alive[k] and closest[k] <= radius
        if caught[k]:
            alive[k] = False
            n += 1
    return n


@numba.njit(cache=True)
def _move_batch(pos, vel, alive, lost, noise, F):
    for b in range(pos.shape[0]):
        move_one(Insects(pos[b], vel[b], alive[b], lost[b]), noise[b], F[0])


@numba.njit(cache=True)
def _capture_batch(pos, vel, alive, tip0, tip1, dt, radius, caught, closest):
    for b in range(pos.shape[0]):
        capture_one(pos[b], vel[b], alive[b], tip0[b], tip1[b], dt, radius, caught[b], closest[b])


def _copy(state: InsectState) -> InsectState:
    return InsectState(np.array(state.pos, dtype=np.float64), np.array(state.vel, dtype=np.float64),
                       np.array(state.alive, dtype=np.bool_), state.n_spawned)


def move(state: InsectState, dt: float, world: WorldParams,
         rng: np.random.Generator | Sequence[np.random.Generator] | None = None) -> tuple[InsectState, np.ndarray]:
    """Fly every live insect for ``dt`` s. Returns the new state and the insects lost this step (B, K).

    Insects bounce between the height band's limits; at the arena walls they bounce or, with
    ``boundary="leave"``, leave and are lost. In an erratic world (``flight_rate`` > 0) their velocities
    then take one Ornstein-Uhlenbeck step (module doc), its (B, K, 3) standard normals drawn from ``rng``
    (one Generator, or one per env: row b from rng[b]), which such a world requires.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be > 0 s, got {dt!r}")
    new = _copy(state)
    B, K = new.alive.shape
    lost = np.zeros_like(new.alive)
    F = flight_record(world, float(dt))
    noise = np.zeros((B, K, 3))
    if F["erratic"][0]:
        if isinstance(rng, np.random.Generator):
            rng.standard_normal(out=noise)
        elif isinstance(rng, Sequence) and len(rng) == B and all(isinstance(g, np.random.Generator) for g in rng):
            for b, g in enumerate(rng):
                g.standard_normal(out=noise[b])
        else:
            raise ValueError(f"rng must be a numpy Generator (or one per env) for erratic flight "
                             f"(flight_rate = {world.flight_rate!r} /s), got {type(rng).__name__}")
    _move_batch(new.pos, new.vel, new.alive, lost, noise, F)
    return new, lost


def _capture_checked(state, tip_from, tip_to, dt, radius):
    tip_from, tip_to = np.asarray(tip_from, float), np.asarray(tip_to, float)
    B = state.pos.shape[0]
    if tip_from.shape != (B, 3) or tip_to.shape != tip_from.shape:
        raise ValueError(f"tip_from and tip_to must have shape ({B}, 3), "
                         f"got {tip_from.shape} and {tip_to.shape}")
    new = _copy(state)
    caught = np.zeros_like(new.alive)
    closest = np.zeros(new.alive.shape)
    _capture_batch(new.pos, new.vel, new.alive, np.ascontiguousarray(tip_from), np.ascontiguousarray(tip_to),
                   float(dt), float(radius), caught, closest)
    return new, caught, closest


def capture(state: InsectState, tip_from: np.ndarray, tip_to: np.ndarray, dt: float,
            world: WorldParams) -> tuple[InsectState, np.ndarray]:
    """Remove the live insects that the tip touched during the step (sticky tip, assumption 4).

    Call after `move` for the same step. Returns the new state and the insects caught (B, K).
    """
    new, caught, _ = _capture_checked(state, tip_from, tip_to, dt, world.capture_radius)
    return new, caught

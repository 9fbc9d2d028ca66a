"""The clairvoyant reachability bound: how many of an episode's insects any agent could catch.

The ceiling of every tier (docs/benchmark.md, "Ceilings"). From an episode's first state (the insects' true
positions and velocities, the body's start) it replays the insects' exact future paths (they fly
deterministically once spawned: `envs.world.insects.move_one`, the env's own kernel) and asks which of them a
body far better than the real one could catch, in the best order. Every assumption is generous:

* the body's head moves horizontally at up to ``speed`` in any direction: the body's terminal speed under
  full force on both horizontal actuators at once (the diagonal, sqrt(2) x 0.5 N) against the body's own
  drag alone (the tip's drag ignored), times `SPEED_MARGIN` for the reactions of the tongue chain (its
  actuators and the tip's drag push the body too); from rest at the start only, it accelerates at up to
  ``accel`` (the same forces plus the jaw's and tongue's actuator limits, on the body's mass and added mass
  alone, times the margin) and never slows down, turns without cost and is always at the top of its depth
  band, so the head is as close to the insects as it can ever be;
* a strike takes no time and the tongue reaches anywhere within ``reach`` = jaw extension + tongue length
  (3 + 15 cm) + the capture radius of the head, in the tongue's plane (the x-z plane through the head: the
  chain swings about world y, so the tip's y is the body's); that is, the head catches insect j at time t
  when |y_head - y_j| <= capture radius and |x_head - x_j| <= sqrt(reach^2 - (z_j - z_head)^2): a box, a
  superset of the true region;
* an insect can be caught until it is lost (the step it leaves the arena) or the episode's time limit; any
  number of insects can be caught at the same instant;
* erratic flight (``flight_rate`` > 0, the ladder's erratic tier): the insects' paths are still exact, flown
  by `move_one` on the episode's own flight draws (``flight_noise``, what the env drew:
  `envs.hunt.batch.HuntBatch.flight_noise`), and each episode's box drift and bounce jump come from the
  fastest velocities its paths take (instead of the world's speed bounds, which a Gaussian velocity has not);
* the order is the best one: an exact dynamic program over the sets of insects caught (up to
  `MAX_EXACT` insects; more fall back to the insects reachable one at a time, a looser upper bound).

The dynamic program keeps, for each set caught, the last insect and where along x the head sat in its box
(one of ``bins`` equal slices of [-reach, reach]), the earliest time the head can be there; it assumes the
head may then be anywhere in that slice's box (a relaxation: only more is reachable). Time runs on a grid
of ``substeps`` points per control period, and every distance test gets a ``slack`` for it: one grid
interval of body travel plus twice the box's drift over it plus the largest jump of an insect's path at a
bounce. So each step only enlarges what the body can do and the count is an upper bound on every agent's
catches in the same episode. docs/benchmark.md lists the numbers.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from .insects import FLIGHT, Insects, flight_record, move_one

SPEED_MARGIN = 1.1  # on the body's terminal speed and acceleration: the tongue chain's reactions
MAX_EXACT = 8  # insects up to which the order is exact (the program has 2^n sets)
BINS = 16  # slices of the head's box along x (converged: docs/benchmark.md)
SUBSTEPS = 4  # time-grid points per control period
NEVER = np.iinfo(np.int64).max // 4
# the generous body and the time grid, one record per episode, as the kernels read them (`ReachModel.params`)
BOUND = np.dtype([("speed", "f8"), ("accel", "f8"), ("reach", "f8"), ("half_y", "f8"), ("head_z", "f8"),
                  ("dt", "f8"), ("steps", "i8"), ("drift", "f8"), ("jump", "f8"), ("bins", "i8"),
                  ("substeps", "i8"), ("slack", "f8")])


class BoundRefused(ValueError):
    """The world lies outside the bound's model (evading insects, insects that outrun the body, no drag, ...):
    no sound bound exists for it, so a report gives none (`pipeline.bounds.bound_refusal`). Bad input
    (shapes, values) stays a plain ValueError."""


# evasion (the ladder's evasive tier): the insects' paths depend on the agent, so no replay of them bounds
# every agent (an agent may trigger an escape that carries an insect into its reach); no bound is given
EVASIVE_REFUSAL = ("the reachability bound is unavailable for evading insects (evade_distance > 0): their paths "
                   "depend on the agent, and replaying any one set of paths bounds no agent")


@dataclass(frozen=True)
class ReachModel:
    """The generous body of the bound, from a HuntConfig (`from_config`), in SI units."""

    speed: float  # m/s, the head's top horizontal speed
    accel: float  # m/s^2, its top acceleration from rest (the first leg)
    reach: float  # m, the tongue's reach from the head + the capture radius
    half_y: float  # m, the capture radius: the box's half width across the tongue's plane
    head_z: float  # m, the head's height at the top of the depth band
    dt: float  # s, control period
    steps: int  # the episode's time limit, control periods
    half_width: float  # m, arena
    height: tuple[float, float]  # m, the insects' height band
    leave: bool  # insects leave the arena (else they bounce)
    drift: float  # m/s, fastest a catch box moves (insect speed + the change of its x half width)
    jump: float  # m, largest jump of an insect's path at a bounce (between two grid points)
    bins: int = BINS
    substeps: int = SUBSTEPS
    # erratic flight (`envs.world.insects.FLIGHT`): the Ornstein-Uhlenbeck step's kept velocity and kicks
    erratic: bool = False
    flight_keep: float = 1.0
    flight_kick: float = 0.0  # m/s per standard normal, horizontal
    flight_kick_z: float = 0.0  # m/s per standard normal, vertical

    @classmethod
    def from_config(cls, config: Any, max_episode_steps: int, bins: int = BINS,
                    substeps: int = SUBSTEPS) -> ReachModel:
        """``config``: a `envs.hunt.HuntConfig` (read by attribute: world, creature, tau_limit, control_dt)."""
        w, c, tau, dt = config.world, config.creature, config.tau_limit, config.control_dt
        if w.evasive:
            raise BoundRefused(EVASIVE_REFUSAL)
        force = math.hypot(tau[1], tau[2])  # N, both horizontal actuators at full force: the diagonal
        a, b = c.body_drag_quadratic, c.body_drag_linear  # a v^2 + b v = force at the terminal speed
        v_term = (-b + math.sqrt(b * b + 4 * a * force)) / (2 * a) if a > 0 else math.inf
        if not math.isfinite(v_term):
            raise BoundRefused("the reachability bound needs water drag on the body (a finite top speed)")
        speed = SPEED_MARGIN * v_term
        accel = SPEED_MARGIN * (force + tau[4] + tau[6]) / (c.m1 + c.body_added_mass)
        if c.q_lower[4] < 0 or c.q_lower[6] < 0:
            raise BoundRefused("the reachability bound assumes the jaw and tongue extensions are >= 0")
        reach = c.q_upper[4] + c.q_upper[6] + w.capture_radius
        head_z = c.q_upper[0] + c.a4
        F = flight_record(w, dt)[0]
        model = cls(speed, accel, reach, w.capture_radius, head_z, dt, int(max_episode_steps), w.arena_half_width,
                    tuple(w.insect_height), w.boundary == "leave", 0.0, 0.0, int(bins), int(substeps),
                    bool(F["erratic"]), float(F["keep"]), float(F["kick"]), float(F["kick_z"]))
        # erratic flight: these speed bounds are the start's; `reachability_counts` takes each episode's from
        # its paths
        return model.with_insect_speeds(w.top_speed, w.climb_speed)

    def with_insect_speeds(self, u: float, climb: float) -> ReachModel:
        """This model for insects flying at most ``u`` m/s horizontally and ``climb`` m/s vertically: the box
        drift and the bounce jump that follow (`BoundRefused` where the body is not faster than the boxes)."""
        dt, reach = self.dt, self.reach
        # the box's half width along x, sqrt(reach^2 - dz^2), over the heights an insect's path takes (a
        # step's climb may overshoot the band before the bounce)
        dz_max = self.height[1] + climb * dt - self.head_z
        if not dz_max < reach:
            raise BoundRefused(f"the reachability bound needs every insect height within the tongue's reach "
                               f"from the top of the depth band: {dz_max:g} m above the head, reach {reach:g} m")
        rho_min = math.sqrt(reach * reach - dz_max * dz_max)
        rho_rate = climb * dz_max / rho_min  # m/s, fastest change of that half width
        drift = u + rho_rate
        bounce = 0.0 if self.leave else u
        jump = 2.0 * dt * (climb * dz_max / rho_min + bounce)
        # the body must outrun a catch box; a jump happens at a bounce, not every step, and enters every
        # distance test as slack, so it is no speed
        if not self.speed > drift:
            raise BoundRefused(f"the reachability bound needs the body faster than the insects' boxes "
                               f"({self.speed:g} m/s against {drift:g} m/s)")
        return dataclasses.replace(self, drift=drift, jump=jump)

    @property
    def slack(self) -> float:
        """m added to every distance test: a grid interval's body travel and twice its box drift, one jump."""
        h = self.dt / self.substeps
        return self.speed * h + 2.0 * self.drift * h + self.jump

    def params(self) -> np.ndarray:
        """The (1,) `BOUND` record the kernels read, filled by name."""
        P = np.zeros(1, dtype=BOUND)
        for name in BOUND.names:
            P[name] = getattr(self, name)
        return P

    def flight(self) -> np.ndarray:
        """The (1,) `envs.world.insects.FLIGHT` record `move_one` flies the insects with, as the env does."""
        F = np.zeros(1, dtype=FLIGHT)
        F["dt"], F["half_width"], F["leave"], F["keep"] = self.dt, self.half_width, self.leave, self.flight_keep
        F["h_lo"], F["h_hi"] = self.height
        F["erratic"], F["kick"], F["kick_z"] = self.erratic, self.flight_kick, self.flight_kick_z
        return F


# ---------------------------------------------------------------------------------------------- kernels
@numba.njit(cache=True)
def _paths(pos0, vel0, idx, steps, F, noise):
    """Each live insect's path as the env flies it: start (post-bounce) position and velocity of every
    control period (steps, n, 3) each, and the last period it can be caught in (n,) (it is lost at its end,
    or the time limit). noise (steps, K, 3): erratic flight's standard normals of every period (read only
    with F.erratic), the env's own."""
    n = idx.shape[0]
    start = np.zeros((steps, n, 3))
    velo = np.zeros((steps, n, 3))
    end = np.full(n, steps, dtype=np.int64)
    pos = np.empty((n, 3))
    vel = np.empty((n, 3))
    alive = np.ones(n, dtype=np.bool_)
    lost = np.zeros(n, dtype=np.bool_)
    kicks = np.zeros((n, 3))
    for i in range(n):
        for d in range(3):
            pos[i, d] = pos0[idx[i], d]
            vel[i, d] = vel0[idx[i], d]
    for k in range(steps):
        for i in range(n):
            for d in range(3):
                start[k, i, d] = pos[i, d]
                velo[k, i, d] = vel[i, d]
        if F.erratic:
            for i in range(n):
                for d in range(3):
                    kicks[i, d] = noise[k, idx[i], d]
        move_one(Insects(pos, vel, alive, lost), kicks, F)
        for i in range(n):
            if lost[i]:
                end[i] = k + 1  # caught during period k + 1 at the latest (1-based), then gone
    return start, velo, end


@numba.njit(cache=True)
def _box(start, velo, g, i, slo, shi, grow, P, out):
    """Insect i's catch box at grid point g (time g h, h = P.dt / P.substeps; g >= 1), x restricted to the
    slice [slo, shi] of offsets from the insect; out = (xlo, xhi, ylo, yhi). False if the slice lies outside
    the box. Its x half width grows by ``grow`` (m: a grid interval's drift, as each caller rounds it), so a
    slice the box held at some instant of the interval before g is never empty at g."""
    sub, reach, head_z, half_y = P.substeps, P.reach, P.head_z, P.half_y
    h = P.dt / sub
    k = (g - 1) // sub  # the control period (0-based) whose piece of path holds grid point g
    s = (g - k * sub) * h  # time into that period, in (0, dt]
    x = start[k, i, 0] + velo[k, i, 0] * s
    y = start[k, i, 1] + velo[k, i, 1] * s
    z = start[k, i, 2] + velo[k, i, 2] * s
    dz = z - head_z
    rho = math.sqrt(max(reach * reach - dz * dz, 0.0)) + grow
    lo = max(slo, -rho)
    hi = min(shi, rho)
    if lo > hi:
        return False
    out[0] = x + lo
    out[1] = x + hi
    out[2] = y - half_y
    out[3] = y + half_y
    return True


@numba.njit(cache=True)
def _earliest(src, g0, first, start, velo, end_g, i, slo, shi, P, box):
    """Earliest grid point g >= g0 at which the head, somewhere in the box ``src`` at g0 (a point for the
    first leg, from rest at g0 = 0), can be in insect i's slice [slo, shi]; NEVER if not before it is lost."""
    speed, accel = P.speed, P.accel
    sub = P.substeps
    h = P.dt / sub
    drift, jump, slack = P.drift, P.jump, P.slack
    step_max = speed * h + drift * h + jump  # most the gap can close per grid point
    g = max(g0, 1)
    while g <= end_g:
        if not _box(start, velo, g, i, slo, shi, drift * h, P, box):
            g += 1
            continue
        gx = max(0.0, box[0] - src[1], src[0] - box[1])
        gy = max(0.0, box[2] - src[3], src[2] - box[3])
        gap = math.sqrt(gx * gx + gy * gy)
        t = (g - g0) * h
        if first:  # from rest: at most accel up to the top speed
            t_acc = speed / accel
            travel = 0.5 * accel * t * t if t < t_acc else speed * t - 0.5 * speed * t_acc
        else:
            travel = speed * t
        excess = gap - travel - slack
        if excess <= 0.0:
            return g
        g += max(1, int(excess / step_max))
    return NEVER


@numba.njit(cache=True)
def _live(alive0):
    """The indices of an episode's live slots."""
    n = 0
    for k in range(alive0.shape[0]):
        n += alive0[k]
    idx = np.empty(n, dtype=np.int64)
    m = 0
    for k in range(alive0.shape[0]):
        if alive0[k]:
            idx[m] = k
            m += 1
    return idx


@numba.njit(cache=True, parallel=True)
def _path_speeds(pos, vel, alive, steps, F, noise, out):
    """out (E, 2): per episode the fastest horizontal speed and |vertical velocity| its insects' paths take."""
    for e in numba.prange(pos.shape[0]):  # F[0] inside the loop: numba's parfors pass no record across
        _, velo, end = _paths(pos[e], vel[e], _live(alive[e]), steps, F[0], noise[e])
        u = 0.0
        w = 0.0
        for i in range(velo.shape[1]):
            for k in range(min(end[i], steps)):
                u = max(u, math.sqrt(velo[k, i, 0] ** 2 + velo[k, i, 1] ** 2))
                w = max(w, abs(velo[k, i, 2]))
        out[e, 0] = u
        out[e, 1] = w


@numba.njit(cache=True)
def _bound_one(pos0, vel0, alive0, value0, head0, P, F, noise, out, vout):
    """One episode: out = (insects spawned, the most any agent catches, those catchable one at a time), vout
    = (their value, the most value any agent catches) with value0 (K,) each insect's value."""
    idx = _live(alive0)
    n = idx.shape[0]
    value = np.empty(n)
    for i in range(n):
        value[i] = value0[idx[i]]
    vout[0] = value.sum()
    reach = P.reach
    steps, sub, M = P.steps, P.substeps, P.bins
    start, velo, end = _paths(pos0, vel0, idx, steps, F, noise)
    width = 2.0 * reach / M
    src = np.empty(4)
    box = np.empty(4)
    src[0] = head0[0]
    src[1] = head0[0]
    src[2] = head0[1]
    src[3] = head0[1]
    out[0] = n
    # alone: each insect from the start
    alone = 0
    alone_value = 0.0
    first = np.full((n, M), NEVER, dtype=np.int64)
    for i in range(n):
        ok = False
        for b in range(M):
            first[i, b] = _earliest(src, 0, True, start, velo, end[i] * sub, i, -reach + b * width,
                                    -reach + (b + 1) * width, P, box)
            ok = ok or first[i, b] < NEVER
        alone += ok
        if ok:
            alone_value += value[i]
    out[2] = alone
    if n > MAX_EXACT:
        out[1] = alone
        vout[1] = alone_value
        return
    T = np.full((1 << n, n, M), NEVER, dtype=np.int64)
    for i in range(n):
        for b in range(M):
            T[1 << i, i, b] = first[i, b]
    best = 0
    best_value = 0.0
    for S in range(1, 1 << n):
        count = 0
        set_value = 0.0
        for i in range(n):
            count += (S >> i) & 1
            if (S >> i) & 1:
                set_value += value[i]
        for j in range(n):
            if not (S >> j) & 1:
                continue
            for b in range(M):
                g0 = T[S, j, b]
                if g0 >= NEVER:
                    continue
                best = max(best, count)
                best_value = max(best_value, set_value)
                _box(start, velo, g0, j, -reach + b * width, -reach + (b + 1) * width, P.drift * P.dt / sub, P,
                     src)
                for i in range(n):
                    if (S >> i) & 1:
                        continue
                    S2 = S | (1 << i)
                    for b2 in range(M):
                        g = _earliest(src, g0, False, start, velo, end[i] * sub, i, -reach + b2 * width,
                                      -reach + (b2 + 1) * width, P, box)
                        if g < T[S2, i, b2]:
                            T[S2, i, b2] = g
    out[1] = best
    vout[1] = best_value


@numba.njit(cache=True, parallel=True)
def _bound_batch(pos, vel, alive, value, head, P, F, noise, out, vout):
    for e in numba.prange(pos.shape[0]):  # F[0] inside the loop: numba's parfors pass no record across
        _bound_one(pos[e], vel[e], alive[e], value[e], head[e], P[e], F[0], noise[e], out[e], vout[e])


def reachability_counts(model: ReachModel, pos: np.ndarray, vel: np.ndarray, alive: np.ndarray,
                        head: np.ndarray, flight_noise: np.ndarray | None = None) -> np.ndarray:
    """(E, 3) int: per episode the insects spawned, the most any agent could catch, and those catchable one
    at a time, from the episodes' first states: insect pos, vel (E, K, 3), alive (E, K), head (E, 2 or 3) m
    (`envs.world.head_position` of the start pose).

    With erratic flight (``model.erratic``) ``flight_noise`` (E, >= model.steps, K, 3) is required: the
    standard normals the env's insects fly on in steps 1, 2, ... (`envs.hunt.batch.HuntBatch.flight_noise`);
    each episode's box drift and jump then come from the fastest velocities of its paths."""
    return reachability(model, pos, vel, alive, head, None, flight_noise)[0]


def reachability_values(model: ReachModel, pos: np.ndarray, vel: np.ndarray, alive: np.ndarray,
                        head: np.ndarray, value: np.ndarray, flight_noise: np.ndarray | None = None) -> np.ndarray:
    """(E, 2) float: per episode the value of the insects spawned and the most value any agent could catch
    (the same program as `reachability_counts`, each set of insects worth the sum of ``value`` (E, K), each
    insect's: the forage tier's prey kinds; all ones give the counts)."""
    return reachability(model, pos, vel, alive, head, value, flight_noise)[1]


def reachability(model: ReachModel, pos: np.ndarray, vel: np.ndarray, alive: np.ndarray, head: np.ndarray,
                 value: np.ndarray | None = None,
                 flight_noise: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(counts (E, 3) int, values (E, 2) float): `reachability_counts` and `reachability_values` from one run
    of the program (``value`` None: every insect worth 1).

    With erratic flight (``model.erratic``) ``flight_noise`` (E, >= model.steps, K, 3) is required: the
    standard normals the env's insects fly on in steps 1, 2, ... (`envs.hunt.batch.HuntBatch.flight_noise`);
    each episode's box drift and jump then come from the fastest velocities of its paths."""
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    vel = np.ascontiguousarray(vel, dtype=np.float64)
    alive = np.ascontiguousarray(alive, dtype=np.bool_)
    head = np.ascontiguousarray(np.asarray(head, dtype=np.float64)[..., :2])
    E, K = alive.shape
    if pos.shape != vel.shape or pos.shape[:2] != alive.shape or head.shape != (E, 2):
        raise ValueError(f"pos, vel (E, K, 3), alive (E, K) and head (E, 2) must agree, got {pos.shape}, "
                         f"{vel.shape}, {alive.shape}, {head.shape}")
    F = model.flight()
    if model.erratic:
        if flight_noise is None:
            raise ValueError("flight_noise: erratic flight needs the episodes' own flight draws (E, steps, K, 3), "
                             "e.g. HuntBatch.flight_noise(range(E), steps) of the env that flew them")
        noise = np.ascontiguousarray(flight_noise, dtype=np.float64)
        if noise.ndim != 4 or noise.shape[0] != E or noise.shape[1] < model.steps or noise.shape[2:] != (K, 3):
            raise ValueError(f"flight_noise must have shape ({E}, >= {model.steps}, {K}, 3), got {noise.shape}")
        speeds = np.zeros((E, 2))
        _path_speeds(pos, vel, alive, model.steps, F, noise, speeds)
        P = np.concatenate([model.with_insect_speeds(u, w).params() for u, w in speeds])
    else:  # straight flight: the draws are not needed
        noise = np.zeros((E, 0, K, 3))
        P = np.repeat(model.params(), E)
    value = np.ones((E, K)) if value is None else np.ascontiguousarray(value, dtype=np.float64)
    if value.shape != (E, K) or not (np.isfinite(value).all() and (value >= 0).all()):
        raise ValueError(f"value must be ({E}, {K}) finite numbers >= 0 (each insect's value), got shape {value.shape}")
    out = np.zeros((E, 3), dtype=np.int64)
    vout = np.zeros((E, 2))
    _bound_batch(pos, vel, alive, value, head, P, F, noise, out, vout)
    return out, vout


def reachability_bound(model: ReachModel, pos: np.ndarray, vel: np.ndarray, alive: np.ndarray,
                       head: np.ndarray, flight_noise: np.ndarray | None = None) -> np.ndarray:
    """(E,) the fraction of each episode's insects any agent could catch (`reachability_counts`)."""
    c = reachability_counts(model, pos, vel, alive, head, flight_noise)
    return c[:, 1] / np.maximum(c[:, 0], 1)

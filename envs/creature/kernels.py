"""Batched numba kernels: forward dynamics, water forces, energy and the integrator.

Pure functions of (state, parameters): the single env and a batch of 4096 run the same code path. The
creature's parameters travel as one `BODY` record (`body_record`), read by name (``body.m1``,
``body.damping``, ``body.q_lower``); the integrator's scratch as one `Work` (`make_work`). Every batch kernel
takes states as (B, n) float64 arrays and the (1,) `BODY` record array, and returns a status code instead of
raising, because numba kernels cannot raise rich errors cheaply: ``OK``, ``NONFINITE`` (an input holds
NaN/inf) or ``SINGULAR`` (D(q) is not positive definite), together with the offending batch index.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from . import _generated as gen
from .water import submerged_fraction, submerged_height

N = gen.N_DOF
NM = gen.N_MASSES
W_ROWS = gen.W_ROWS  # rows of the water array w: buoyancy, linear drag, quadratic drag, sphere radius
# the creature's parameters as one record (`body_record`), every kernel reads them by name: the fields the
# generated kernels read (the table's PARAMETERS, damping, arm, w (W_ROWS, N_MASSES)), then the joint limits
BODY = np.dtype([*gen.BODY_FIELDS, ("q_lower", "f8", (N,)), ("q_upper", "f8", (N,))])
OK, NONFINITE, SINGULAR, STALLED = 0, 1, 2, 3
MAX_STEPS = 100_000  # integrator steps in one interval before its rescue (`carry_on`); twice this: STALLED
# ROSW steps in one interval after which RK4 finishes it (`carry_on`): a v2 control period takes 2-20 steps;
# one that took this many was crawling at H_MIN, 1e-9 s a step, at a moment its error estimate cannot resolve
STALL_STEPS = 2000
RK4_FALLBACK_STEP = 5e-4  # s: v1's converged RK4 step (0.02 s / 40)
_PD_RTOL = 1e-12  # a Cholesky pivot below this fraction of its diagonal counts as singular


@numba.njit(cache=True, inline="always")
def _all_finite(x: np.ndarray) -> bool:
    for v in x.flat:
        if not math.isfinite(v):
            return False
    return True


@numba.njit(cache=True)
def cholesky_factor(A: np.ndarray) -> bool:
    """In-place Cholesky factor (lower triangle) of symmetric positive definite A. False if not PD."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        d0 = s
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > _PD_RTOL * d0:
            return False
        ljj = math.sqrt(s)
        A[j, j] = ljj
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / ljj
    return True


@numba.njit(cache=True)
def cholesky_back(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """Solve L L^T x = b with the factor from `cholesky_factor`."""
    n = A.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * x[k]
        x[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= A[k, i] * x[k]
        x[i] = s / A[i, i]


@numba.njit(cache=True)
def inertia(q, body, D) -> None:
    """D(q) plus the diagonal armature."""
    gen.mass_matrix(q, body, D)
    arm = body.arm
    for i in range(N):
        D[i, i] += arm[i]


@numba.njit(cache=True)
def water_force(q, qd, body, jac, pos, out) -> None:
    """Generalized buoyancy + drag force: sum_b J_b^T F_b, F_b = f_b (buoy_b e_z - (lin_b + quad_b |v_b|) v_b),
    f_b the submerged fraction of mass point b; jac (N_MASSES, 3, N), pos (N_MASSES, 3) scratch."""
    w = body.w
    gen.mass_jacobians(q, body, jac)
    gen.mass_positions(q, body, pos)
    for i in range(N):
        out[i] = 0.0
    for b in range(NM):
        sub = submerged_fraction(pos[b, 2], w[3, b])
        v0 = 0.0
        v1 = 0.0
        v2 = 0.0
        for k in range(N):
            v0 += jac[b, 0, k] * qd[k]
            v1 += jac[b, 1, k] * qd[k]
            v2 += jac[b, 2, k] * qd[k]
        c = w[1, b] + w[2, b] * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        f0 = -sub * c * v0
        f1 = -sub * c * v1
        f2 = sub * (w[0, b] - c * v2)
        for k in range(N):
            out[k] += jac[b, 0, k] * f0 + jac[b, 1, k] * f1 + jac[b, 2, k] * f2


@numba.njit(cache=True, inline="always")
def _moving(flow) -> bool:
    """The water's velocity flow (3,) is not zero (a current: the drag's relative-velocity kernels)."""
    return flow[0] != 0.0 or flow[1] != 0.0 or flow[2] != 0.0


@numba.njit(cache=True, inline="always")
def accel(q, qd, tau, body, water, flow, out) -> bool:
    """qdd = D^-1 (tau + Q_water - C qd - g) by the generated sparse LDL^T. False if D is singular. ``flow``
    (3,): the water's velocity, m/s, that the drag acts relative to (a current; zeros: still water, which
    takes the still-water kernel, so a world without currents computes exactly what it did before them)."""
    if water:
        if _moving(flow):
            return gen.forward_dynamics_wet_flow(q, qd, tau, body, flow, out)
        return gen.forward_dynamics_wet(q, qd, tau, body, out)
    return gen.forward_dynamics(q, qd, tau, body, out)


@numba.njit(cache=True, inline="always")
def locked_accel(q, qd, tau, body, water, flow, lock, out) -> bool:
    """Acceleration with the coordinates in ``lock`` held still (qdd_i = 0): solves D_ff qdd_f = h_f."""
    any_lock = False
    for i in range(N):
        any_lock |= lock[i]
    if not any_lock:
        return accel(q, qd, tau, body, water, flow, out)
    if water:
        if _moving(flow):
            return gen.forward_dynamics_wet_flow_locked(q, qd, tau, body, flow, lock, out)
        return gen.forward_dynamics_wet_locked(q, qd, tau, body, lock, out)
    return gen.forward_dynamics_locked(q, qd, tau, body, lock, out)


@numba.njit(cache=True)
def forward_dynamics_one(q, qd, tau, body):
    """Single-state rigid-body fast path: few arguments, since numba's dispatch costs ~0.15 us each; body
    the (1,) `BODY` record array."""
    if not (_all_finite(q) and _all_finite(qd) and _all_finite(tau)):
        raise ValueError("q, qd or tau contains NaN or inf")
    out = np.empty(N)
    if not gen.forward_dynamics(q, qd, tau, body[0], out):
        raise ValueError("mass matrix D(q) is singular (the report's mass model is, at every q, without armature)")
    return out


def body_record(params) -> np.ndarray:
    """The (1,) `BODY` record array of a `envs.creature.CreatureParams`: each field named like one of its
    parameters (the generated PARAMETERS, q_lower, q_upper) copied by name, then its joint damping, armature
    (plus the body's added mass: `armature_vector`) and water arrays (`water_arrays`)."""
    body = np.zeros(1, dtype=BODY)
    derived = {"damping": params.joint_damping, "arm": params.armature_vector(), "w": params.water_arrays()}
    for name in BODY.names:
        body[name] = derived[name] if name in derived else getattr(params, name)
    return body


@numba.njit(cache=True)
def batch_forward_dynamics(Q, QD, TAU, body, water, FLOW, out):
    """qdd for every state b, the water moving at FLOW[b] (B, 3). Returns (status, batch index)."""
    rec = body[0]
    for b in range(Q.shape[0]):
        if not (_all_finite(Q[b]) and _all_finite(QD[b]) and _all_finite(TAU[b])):
            return NONFINITE, b
        if not accel(Q[b], QD[b], TAU[b], rec, water, FLOW[b], out[b]):
            return SINGULAR, b
    return OK, -1


@numba.njit(cache=True)
def _impact(q, qd, blocked, body, work) -> bool:
    """Plastic impact that stops the ``blocked`` coordinates: dqd = -Minv[:, S] (Minv[S, S])^-1 qd_S.

    It is the velocity change of least kinetic energy that zeroes qd_S, so it only removes energy.
    False if D is singular."""
    D, Minv, e = work.D, work.Minv, work.e
    inertia(q, body, D)
    if not cholesky_factor(D):
        return False
    idx = np.empty(N, dtype=np.int64)
    k = 0
    for i in range(N):
        if blocked[i]:
            idx[k] = i
            k += 1
    for a in range(k):  # the blocked columns of D^-1
        for j in range(N):
            e[j] = 1.0 if j == idx[a] else 0.0
        cholesky_back(D, e, Minv[:, a])
    M = np.empty((k, k))
    rhs = np.empty(k)
    lam = np.empty(k)
    for a in range(k):
        for b in range(k):
            M[a, b] = Minv[idx[a], b]
        rhs[a] = qd[idx[a]]
    if not cholesky_factor(M):
        return False
    cholesky_back(M, rhs, lam)
    for i in range(N):
        dv = 0.0
        for a in range(k):
            dv += Minv[i, a] * lam[a]
        qd[i] -= dv
    for a in range(k):
        qd[idx[a]] = 0.0
    return True


@numba.njit(cache=True)
def _enforce_limits(q, qd, body, work) -> bool:
    """Clamp q into the body's [q_lower, q_upper]; a plastic impact (`_impact`) on the coordinates that sit
    on a limit moving outward. A coordinate the impact pushes outward on its limit joins them and the impact
    is solved again (at most n times). Returns False if D is singular."""
    lo, hi = body.q_lower, body.q_upper
    blocked = np.zeros(N, dtype=np.bool_)
    hit = False
    for i in range(N):
        q[i] = min(max(q[i], lo[i]), hi[i])
        if (q[i] <= lo[i] and qd[i] < 0.0) or (q[i] >= hi[i] and qd[i] > 0.0):
            blocked[i] = True
            hit = True
    if not hit:
        return True
    v0 = qd.copy()
    for _ in range(N):
        for i in range(N):
            qd[i] = v0[i]
        if not _impact(q, qd, blocked, body, work):
            return False
        more = False
        for i in range(N):
            if not blocked[i] and ((q[i] <= lo[i] and qd[i] < 0.0) or (q[i] >= hi[i] and qd[i] > 0.0)):
                blocked[i] = True
                more = True
        if not more:
            break
    return True


# ---- the integrator: explicit Runge-Kutta steps with joint-limit events located inside each step ----
# Classical RK4 in fixed steps: the env's, `CreatureModel.step`'s and the convergence tests' reference.
T_REST = 1e-7  # s: a hop off a limit shorter than this counts as resting on it (error ~ |a| T_REST^2 / 8)
HELD_FRAC = 1e-3  # a resting coordinate that passes its limit within this fraction of a step is held
H_MIN = 1e-9  # s: the shortest step an event or a lift-off may cut a step down to

# Integrators (`advance`'s ``method``): RK4, v1's classical RK4 in fixed steps; ROSW, v2's ROS34PW2 with its
# embedded error estimate, the step chosen per env so the estimate stays within ``tol``.
RK4, ROSW = 0, 1
# RK4 whose held coordinates stay held to the interval's end (no lift-off inside it): the rescue of an interval
# that still crawls after MAX_STEPS steps (`carry_on`), where it used to stop with STALLED
RK4_HELD = 2


def _rosw_tableau():
    """ROS34PW2 (Rang & Angermann 2005, BIT 45:761): a 4-stage L-stable Rosenbrock-W pair of order 3(2), in
    the transformed form of Hairer & Wanner (1996, IV.7, eq. 7.25) that needs no product with J: stage
    (1/(h gamma) - J) u_i = f(y0 + sum_j A_ij u_j) + sum_j C_ij u_j / h, y1 = y0 + sum_i M_i u_i; E the
    difference of the two solutions' weights (the error estimate). A W-method keeps its order with any J:
    ours holds only the stiff part, the muscles' damping."""
    g = 4.3586652150845900e-01
    alpha = np.zeros((4, 4))
    alpha[1, 0] = 8.7173304301691801e-01
    alpha[2, 0], alpha[2, 1] = 8.4457060015369423e-01, -1.1299064236484185e-01
    alpha[3, 2] = 1.0
    gam = np.diag([g] * 4)
    gam[1, 0] = -8.7173304301691801e-01
    gam[2, 0], gam[2, 1] = -9.0338057013044082e-01, 5.4180672388095326e-02
    gam[3, 0], gam[3, 1], gam[3, 2] = 2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01
    b = np.array([2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, 4.3586652150845900e-01])
    b_hat = np.array([3.7810903145819369e-01, -9.6042292212423178e-02, 5.0e-01, 2.1793326075422950e-01])
    inv = np.linalg.inv(gam)
    return g, alpha @ inv, np.diag(1.0 / np.diag(gam)) - inv, b @ inv, (b - b_hat) @ inv


RW_GAMMA, RW_A, RW_C, RW_M, RW_E = _rosw_tableau()
RW_STAGES = 4
# m per unit of each coordinate in the error norm: 1 for the prismatic ones (m); the lever from the revolute
# jaw (q5) and tongue (q7) pitch to the tip (about the tongue's reach out, 0.15 m) for the angles
ERR_SCALE = np.array([1.0, 1.0, 1.0, 0.15, 1.0, 0.15, 1.0])
SAFETY, GROW_MAX, SHRINK_MIN = 0.9, 4.0, 0.2  # the step-size controller's (Hairer, Norsett & Wanner II.4)


@numba.njit(cache=True)
def _stages(tau, body, water, h, work) -> bool:
    """One classical RK4 step of h for q' = v, v' = a(q, v) from work's (q0, v0) into its (q1, v1), work.lock
    held; work.k0 must hold a(q0, v0). The q-stage slopes are v0, v0 + h/2 k0, v0 + h/2 k1, v0 + h k2 (written
    out: q' = v needs no evaluation)."""
    q0, v0, q1, v1, qa, va, lock = work.q0, work.v0, work.q1, work.v1, work.qa, work.va, work.lock
    k0, k1, k2, k3 = work.k0, work.k1, work.k2, work.k3
    hh = 0.5 * h
    for i in range(N):
        qa[i] = q0[i] + hh * v0[i]
        va[i] = v0[i] + hh * k0[i]
    ok = locked_accel(qa, va, tau, body, water, work.flow, lock, k1)
    for i in range(N):
        qa[i] = q0[i] + hh * (v0[i] + hh * k0[i])
        va[i] = v0[i] + hh * k1[i]
    ok &= locked_accel(qa, va, tau, body, water, work.flow, lock, k2)
    for i in range(N):
        qa[i] = q0[i] + h * (v0[i] + hh * k1[i])
        va[i] = v0[i] + h * k2[i]
    ok &= locked_accel(qa, va, tau, body, water, work.flow, lock, k3)
    for i in range(N):
        q1[i] = q0[i] + h * (v0[i] + h * (k0[i] + k1[i] + k2[i]) / 6.0)
        v1[i] = v0[i] + h * (k0[i] + 2.0 * k1[i] + 2.0 * k2[i] + k3[i]) / 6.0
    return ok


@numba.njit(cache=True)
def _stages_w(tau, body, water, h, tol, work) -> float:
    """One ROS34PW2 step of h from work's (q0, v0) into its (q1, v1), work.lock held; work.k0 must hold
    a(q0, v0). Returns the error estimate over ``tol`` (a step is accepted at <= 1; inf where a stage is not
    finite), or -1.0 if D is singular.

    J, the part of the Jacobian the stages solve with, is the damping's: d(q')/dv = I, d(v')/dv = -D0^-1 B
    (D0 = D(q0), B the joint damping; the muscles' 0.3-0.5 ms modes that make explicit steps short). Each
    stage's system (1/(h gamma) - J) (u_q, u_v) = (r_q, r_v) then reduces to one 7x7 solve,
    (D0 + h gamma B) u_v = h gamma D0 r_v, u_q = h gamma (r_q + u_v), factored once per step; the held
    coordinates drop out of it (their rows are the identity, their increments zero)."""
    q0, v0, q1, v1, qa, va, lock = work.q0, work.v0, work.q1, work.v1, work.qa, work.va, work.lock
    D0, W, uq, uv, e, f = work.D0, work.W, work.uq, work.uv, work.e, work.k1
    damp = body.damping
    hg = h * RW_GAMMA
    inertia(q0, body, D0)
    for i in range(N):
        for j in range(N):
            W[i, j] = 0.0 if (lock[i] or lock[j]) else D0[i, j]
        W[i, i] = 1.0 if lock[i] else D0[i, i] + hg * damp[i]
    if not cholesky_factor(W):
        return -1.0
    ok = True
    for st in range(RW_STAGES):
        if st == 0:
            for i in range(N):
                qa[i] = q0[i]
                va[i] = v0[i]
                f[i] = work.k0[i]
        else:
            for i in range(N):
                sq = q0[i]
                sv = v0[i]
                for j in range(st):
                    sq += RW_A[st, j] * uq[j, i]
                    sv += RW_A[st, j] * uv[j, i]
                qa[i] = sq
                va[i] = sv
            ok &= locked_accel(qa, va, tau, body, water, work.flow, lock, f)
        # right-hand sides: r_q (in work.k2), r_v (in f)
        rq = work.k2
        for i in range(N):
            cq = va[i]
            cv = f[i]
            for j in range(st):
                cq += RW_C[st, j] / h * uq[j, i]
                cv += RW_C[st, j] / h * uv[j, i]
            rq[i] = 0.0 if lock[i] else cq
            f[i] = 0.0 if lock[i] else cv
        for i in range(N):
            acc = 0.0
            for j in range(N):
                acc += D0[i, j] * f[j]
            e[i] = 0.0 if lock[i] else hg * acc
        cholesky_back(W, e, uv[st])
        for i in range(N):
            uq[st, i] = 0.0 if lock[i] else hg * (rq[i] + uv[st, i])
    if not ok:
        return -1.0
    err = 0.0
    for i in range(N):
        sq = q0[i]
        sv = v0[i]
        eq = 0.0
        ev = 0.0
        for j in range(RW_STAGES):
            sq += RW_M[j] * uq[j, i]
            sv += RW_M[j] * uv[j, i]
            eq += RW_E[j] * uq[j, i]
            ev += RW_E[j] * uv[j, i]
        q1[i] = sq
        v1[i] = sv
        # a position error, and a velocity error's position over the step (both m at the tip)
        x = ERR_SCALE[i] * (abs(eq) + h * abs(ev)) / tol
        err = x if (x > err or not math.isfinite(x)) else err
    return err if math.isfinite(err) else math.inf


@numba.njit(cache=True)
def _take(method, tau, body, water, h, tol, work) -> bool:
    """One step of h by ``method`` (RK4 or ROSW) from work's start into its end; False if D is singular."""
    if method == RK4:
        work.stats[1] += 3.0
        return _stages(tau, body, water, h, work)
    work.stats[1] += RW_STAGES - 1
    return _stages_w(tau, body, water, h, tol, work) >= 0.0


@numba.njit(cache=True, inline="always")
def hermite(q0, v0, q1, v1, h, s):
    """Cubic Hermite interpolant of one coordinate at fraction s of a step of h (positions and velocities
    at both ends): the dense output the events and the tip path use."""
    s2 = s * s
    s3 = s2 * s
    return ((2.0 * s3 - 3.0 * s2 + 1.0) * q0 + (s3 - 2.0 * s2 + s) * h * v0 + (3.0 * s2 - 2.0 * s3) * q1
            + (s3 - s2) * h * v1)


@numba.njit(cache=True)
def _crossing(q0, v0, q1, v1, h, limit, below, b) -> float:
    """Fraction of the step at which the interpolated coordinate first passes ``limit``, bisecting [0, b]
    (the interpolant is past the limit at b)."""
    a = 0.0
    for _ in range(40):
        m = 0.5 * (a + b)
        x = hermite(q0, v0, q1, v1, h, m)
        if (x < limit) if below else (x > limit):
            b = m
        else:
            a = m
    return b


@numba.njit(cache=True)
def _first_exit(q0, v0, q1, v1, h, lo, hi) -> float:
    """Fraction of the step at which one coordinate's Hermite interpolant first leaves [lo, hi], or 2.0.

    Checks the end and the cubic's turning points, so an excursion that leaves and comes back within
    the step is found too."""
    # H'(s) / h = c2 s^2 + c1 s + c0 for the cubic through (q0, h v0) and (q1, h v1)
    d = (q1 - q0) / h
    c2 = 3.0 * (v0 + v1 - 2.0 * d)
    c1 = 2.0 * (3.0 * d - 2.0 * v0 - v1)
    c0 = v0
    first = 2.0
    r0 = 2.0  # turning points in (0, 1), then the end
    r1 = 2.0
    if abs(c2) > 1e-300:
        disc = c1 * c1 - 4.0 * c2 * c0
        if disc >= 0.0:
            r = math.sqrt(disc)
            r0 = (-c1 - r) / (2.0 * c2)
            r1 = (-c1 + r) / (2.0 * c2)
    elif abs(c1) > 1e-300:
        r0 = -c0 / c1
    for k in range(3):
        s = r0 if k == 0 else (r1 if k == 1 else 1.0)
        if not (0.0 < s <= 1.0) or s >= first:
            continue
        x = hermite(q0, v0, q1, v1, h, s)
        if x < lo:
            first = _crossing(q0, v0, q1, v1, h, lo, True, s)
        elif x > hi:
            first = _crossing(q0, v0, q1, v1, h, hi, False, s)
    return first


# the integrator's scratch (`make_work`: allocate once per batch call, reuse for every state): D, Minv, e
# (impacts), k0..k3 (the RK4 slopes), qa, va (a stage), q0, v0 (the step's start), q1, v1 (its end), v_end
# (the end velocity before any impact), a (the acceleration at the current state), au0 (each held
# coordinate's outward push when it was held), au1 (scratch), lock (held coordinates), first (held in the
# first round: pushed out with nothing else held), meta (meta[0]: 1.0 when a carries over to the next step,
# 0.0 to compute it afresh; meta[1]: ROSW's proposed next step, s; meta[2]: the env's first step of an
# interval, s: `envs.hunt.core._hunt_physics`), flow (the water's
# velocity), D0, W, uq, uv (ROSW: D at the step's start, the factored stage matrix, each stage's increments),
# stats (stats[0] steps taken, stats[1] forward-dynamics evaluations, stats[2] steps rejected, stats[3]
# intervals that `carry_on` handed to RK4: counters the benchmarks and the env's physics record read).
# Callers read q0, v0 and v_end for the step's dense output.
Work = namedtuple("Work", ["D", "Minv", "e", "k1", "k2", "k3", "k0", "qa", "va", "q0", "v0", "q1", "v1", "v_end",
                           "a", "au0", "au1", "lock", "first", "meta", "flow", "D0", "W", "uq", "uv", "stats"])


@numba.njit(cache=True)
def make_work():
    """A fresh `Work`."""
    return Work(np.empty((N, N)), np.empty((N, N)), np.empty(N), np.empty(N), np.empty(N), np.empty(N),
                np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N),
                np.empty(N), np.empty(N), np.zeros(N), np.zeros(N), np.zeros(N, dtype=np.bool_),
                np.zeros(N, dtype=np.bool_), np.zeros(3), np.zeros(3), np.empty((N, N)), np.empty((N, N)),
                np.empty((RW_STAGES, N)), np.empty((RW_STAGES, N)), np.zeros(4))


@numba.njit(cache=True)
def _start_accel(q, v, tau, body, water, limits, h, work) -> bool:
    """The acceleration work.a at (q, v), with the coordinates that sit on a limit and are pushed outward
    held there (work.lock; their rows and columns drop out of D qdd = h: an active-set solve). Run when no
    valid acceleration carries over (a control period's start, after an event, a lift-off or a one-step
    hold); `advance` keeps the holds in between and finds lift-off inside its step."""
    lo, hi = body.q_lower, body.q_upper
    lock, a = work.lock, work.a
    t_rest = min(h, T_REST)
    au0, first = work.au0, work.first
    for i in range(N):
        lock[i] = False
        first[i] = False
    ok = accel(q, v, tau, body, water, work.flow, a)
    if limits:
        # grow the held set until no free coordinate on a limit is pushed outward (two coupled contacts,
        # such as the jaw at pi with the jaw extension at its stop, are held together, not in turns)
        moving = False
        for rnd in range(N):
            more = False
            for i in range(N):
                # resting on the limit: moving away so slowly that the push back would undo it within
                # T_REST (2 |v| / |a| < T_REST, or the step): without this, a coordinate an impact left
                # creeping away would bounce in ever smaller hops
                if not lock[i] and ((q[i] <= lo[i] and a[i] < 0.0 and 2.0 * v[i] < -a[i] * t_rest)
                                    or (q[i] >= hi[i] and a[i] > 0.0 and 2.0 * v[i] > -a[i] * t_rest)):
                    lock[i] = True
                    first[i] = rnd == 0
                    au0[i] = a[i]
                    more = True
                    moving |= v[i] != 0.0
            if not more:
                break
            if moving:  # stopping a creeping coordinate is an impact: the others feel it
                ok &= _impact(q, v, lock, body, work)
                moving = False
            ok &= locked_accel(q, v, tau, body, water, work.flow, lock, a)
    return ok


@numba.njit(cache=True)
def _controlled(tau, body, water, limits, h, tol, work):
    """A ROS34PW2 step from work's start, retaken shorter until its error estimate is within tol. Returns
    (h taken, False if D is singular); work.meta[1] gets the next step's proposal (the elementary
    controller: h (0.9 / err)^(1/3), between 0.2 and 4 times h; the embedded solution is of order 2).

    A step that ends within two steps' travel of a limit (``limits``) is held to NEAR_LIMIT_TOL of tol:
    the order in which two coordinates reach their limits decides the impacts' outcome (a plastic impact
    on one moves the others through D), so the approach to a contact is integrated as finely as the
    reference's, and the impact is located where the reference locates it."""
    while True:
        work.stats[1] += RW_STAGES - 1
        err = _stages_w(tau, body, water, h, tol, work)
        if err < 0.0:
            return h, False
        if limits and err <= 1.0 and _nears_limit(work.q1, work.v1, work.lock, body, h):
            err /= NEAR_LIMIT_TOL
        if err <= 1.0 or h <= H_MIN:
            break
        work.stats[2] += 1.0
        h = max(h * max(SHRINK_MIN, SAFETY * err ** (-1.0 / 3.0)), H_MIN)
    grow = GROW_MAX if err <= (SAFETY / GROW_MAX) ** 3 else SAFETY * err ** (-1.0 / 3.0)
    work.meta[1] = h * grow
    return h, True


NEAR_LIMIT_TOL = 0.1  # of tol: the error allowed on a step that ends near a limit (`_controlled`)


@numba.njit(cache=True)
def _nears_limit(q1, v1, lock, body, h) -> bool:
    """Whether a free coordinate at (q1, v1) is within 2 h of travel of the limit it moves toward."""
    lo, hi = body.q_lower, body.q_upper
    for i in range(N):
        if lock[i]:
            continue
        reach = 2.0 * h * v1[i]
        if (reach > 0.0 and q1[i] + reach >= hi[i]) or (reach < 0.0 and q1[i] + reach <= lo[i]):
            return True
    return False


@numba.njit(cache=True)
def advance(q, v, tau, body, water, limits, h, work, method, tol):
    """One step of at most h seconds from (q, v), in place, tau held. Returns (status, h taken).

    ``method`` RK4: a classical RK4 step of h (v1). ROSW: a ROS34PW2 step (`_stages_w`), shortened until its
    error estimate is within ``tol`` (m at the tip), and work.meta[1] the step the controller proposes next.

    Joint limits (``limits``: the body's q_lower, q_upper): a coordinate that rests on a limit and is pushed
    outward is held there (`_start_accel`); one the step carries past a limit (or to a turning point past it)
    marks an event: its time is found on the step's cubic Hermite interpolant, the step is retaken to that
    time (RK4; ROSW takes the state there from its dense output, `_cut_dense`), the coordinate is put on its
    limit and a plastic impact stops it (`_enforce_limits`). So a contact happens where it happens, not at the
    end of a step, and the step taken is then shorter than h. work.q0, work.v0 and work.v_end afterwards hold
    the step's start and end velocity before any impact for the caller's dense output; a caller starts a new
    interval with work.meta[0] = 0.0.
    """
    lo, hi = body.q_lower, body.q_upper
    held_on = method == RK4_HELD  # RK4 without lift-off inside the step
    if held_on:
        method = RK4
    k0, q0, v0, q1, v1, v_end = work.k0, work.q0, work.v0, work.q1, work.v1, work.v_end
    a, au0, au1, lock, first, meta = work.a, work.au0, work.au1, work.lock, work.first, work.meta
    lifted = False
    if meta[0] == 0.0:
        work.stats[1] += 1.0
        if not _start_accel(q, v, tau, body, water, limits, h, work):
            return SINGULAR, 0.0
        meta[0] = 1.0
    for i in range(N):
        q0[i] = q[i]
        v0[i] = v[i]
        k0[i] = a[i]
    work.stats[0] += 1.0
    while True:
        if method == RK4:
            ok = _take(method, tau, body, water, h, tol, work)
        else:
            h, ok = _controlled(tau, body, water, limits, h, tol, work)
        work.stats[1] += 1.0
        ok &= locked_accel(q1, v1, tau, body, water, work.flow, lock, a)
        if not ok:
            return SINGULAR, 0.0
        if not (_all_finite(q1) and _all_finite(v1)):
            return NONFINITE, 0.0
        if not limits:
            break
        # a coordinate that rests on its limit (not moving away) and passes it within the step is held
        # there instead (its force turned outward during the step): no event at the step's very start,
        # no chatter. One that starts moving away and comes back is an ordinary event below.
        held = False
        for i in range(N):
            if not lock[i] and ((q0[i] <= lo[i] and v0[i] <= 0.0 and q1[i] < lo[i])
                                or (q0[i] >= hi[i] and v0[i] >= 0.0 and q1[i] > hi[i])):
                if _first_exit(q0[i], v0[i], q1[i], v1[i], h, lo[i], hi[i]) > HELD_FRAC:
                    continue  # it dips inside first and comes back: an ordinary event below
                lock[i] = True
                first[i] = False
                au0[i] = 0.0  # held for this step only: no lift-off to find
                v0[i] = 0.0
                held = True
        if not held:
            break
        if not locked_accel(q0, v0, tau, body, water, work.flow, lock, k0):
            return SINGULAR, 0.0
    if limits and not held_on:
        # lift-off inside the step: a held coordinate whose push (the acceleration without holds) turns
        # inward during the step is released where it turns (linear in time between the step's ends), so
        # the step is retaken to that time and the next one starts free
        # (first-round holds against the free acceleration, the others against the one with the first
        # round held: how each was judged at the start)
        frac = 2.0
        for rnd in range(2):
            any_here = False
            for i in range(N):
                any_here |= lock[i] and (first[i] == (rnd == 0)) and au0[i] != 0.0
            if not any_here:
                continue
            work.stats[1] += 1.0
            ok = accel(q1, v1, tau, body, water, work.flow, au1) if rnd == 0 else locked_accel(
                q1, v1, tau, body, water, work.flow, first, au1)
            if not ok:
                return SINGULAR, 0.0
            for i in range(N):
                if lock[i] and (first[i] == (rnd == 0)) and au0[i] != 0.0:
                    if au0[i] * au1[i] <= 0.0:
                        frac = min(frac, au0[i] / (au0[i] - au1[i]))
                    au0[i] = au1[i]  # the push now: what the next step's lift-off check starts from
        lifted = frac < 1.0
        if lifted:
            h = max(frac * h, H_MIN)
            if not _take(method, tau, body, water, h, tol, work):
                return SINGULAR, 0.0
    for i in range(N):
        v_end[i] = v1[i]
    valid = True
    if limits:
        frac = 2.0
        for i in range(N):
            if lock[i]:
                continue
            # the cubic Hermite strays from its chord by at most 0.0962 |q1 - q0| + 4/27 h (|v0| + |v1|):
            # well inside the limits, no event to look for
            reach = 0.0963 * abs(q1[i] - q0[i]) + 0.1482 * h * (abs(v0[i]) + abs(v_end[i]))
            if min(q0[i], q1[i]) - reach > lo[i] and max(q0[i], q1[i]) + reach < hi[i]:
                continue
            frac = min(frac, _first_exit(q0[i], v0[i], q1[i], v1[i], h, lo[i], hi[i]))
        if frac <= 1.0:
            if method == RK4 or lifted:
                h = max(frac * h, H_MIN)
                ok = _take(method, tau, body, water, h, tol, work)
            else:  # ROSW: the state at the event from the step's dense output, of the method's order
                ok = _cut_dense(work, h, frac)
                h = max(frac * h, H_MIN)
            # the coordinates the retaken step brings to (or within rounding of) their limits hit them now
            for i in range(N):
                span = 1e-9 * (hi[i] - lo[i])
                if q1[i] < lo[i] + span:
                    q1[i] = lo[i]
                elif q1[i] > hi[i] - span:
                    q1[i] = hi[i]
            for i in range(N):
                v_end[i] = v1[i]
            ok &= _enforce_limits(q1, v1, body, work)
            if not ok:
                return SINGULAR, 0.0
            valid = False
        # the holds carry over to the next step, with the end's acceleration, unless a coordinate lifted
        # off (the retaken step's end acceleration is not computed) or was held for this step only
        valid &= not lifted
        for i in range(N):
            valid &= not (lock[i] and au0[i] == 0.0)
    for i in range(N):
        q[i] = q1[i]
        v[i] = v1[i]
    meta[0] = 1.0 if valid else 0.0
    return OK, h


@numba.njit(cache=True)
def _cut_dense(work, h, frac) -> bool:
    """Cut the step of h that just ended at (work.q1, work.v1) to fraction frac on its cubic Hermite dense
    output: positions from (q0, v0, q1, v1), velocities from (v0, k0, v1, a), the accelerations at its ends;
    ROSW's events take this instead of retaking the step (4 dynamics evaluations saved, error O(h^4) as the
    step's own). work.a no longer belongs to the end: the next step computes its start afresh."""
    q0, v0, q1, v1, k0, a = work.q0, work.v0, work.q1, work.v1, work.k0, work.a
    for i in range(N):
        qe = hermite(q0[i], v0[i], q1[i], v1[i], h, frac)
        v1[i] = hermite(v0[i], k0[i], v1[i], a[i], h, frac)
        q1[i] = qe
    return _all_finite(q1) and _all_finite(v1)


@numba.njit(cache=True)
def carry_on(steps, method, h, stats):
    """(method, h, stalled) to go on with after ``steps`` steps of an interval, h RK4's step: ROSW that has
    taken STALL_STEPS hands the rest of the interval to RK4 steps of RK4_FALLBACK_STEP (counted in
    stats[3]); an interval still going past MAX_STEPS steps (RK4 too crawls: several coordinates held at
    their limits whose holds and lift-offs chatter, each step cut to a lift-off a fraction into it) goes on
    in RK4_HELD steps, its holds kept to its end; past 2 MAX_STEPS it has stalled (an error, never a hang).
    Every interval that finished before the rescue existed finishes in the same steps."""
    if steps == STALL_STEPS and method == ROSW:
        stats[3] += 1.0
        return RK4, RK4_FALLBACK_STEP, False
    if steps > MAX_STEPS and method != RK4_HELD:
        return RK4_HELD, h if method == RK4 else RK4_FALLBACK_STEP, False
    return method, h, steps > 2 * MAX_STEPS


@numba.njit(cache=True, inline="always")
def fit_step(h, remaining):
    """The next step toward an interval's end ``remaining`` s away from a proposal of h: the rest when it
    is within h, half of it when it is within 2 h (no sliver of a last step), else h."""
    if h >= remaining:
        return remaining
    if 2.0 * h > remaining:
        return 0.5 * remaining
    return h


def batch_integrate(Q, QD, TAU, body, water, limits, dt, n_sub, FLOW, method, tol, stats):
    """Advance every state (Q[b], QD[b]) in place by dt, TAU[b] and the water's velocity FLOW[b] (B, 3) held;
    body the (1,) `BODY` record array. ``method`` RK4: steps of dt / n_sub; ROSW: error-controlled steps
    within ``tol`` (m at the tip), the first of dt / n_sub. stats (3,) or (4,) adds the steps taken, the
    forward-dynamics evaluations, the steps rejected and (4,) the intervals RK4 finished (`carry_on`).
    Returns (status, batch index).

    Joint limits as in `advance` (an event shortens its step; the next steps keep the length); a state that
    starts outside its limits is first clamped into them. Batches of at least `PARALLEL_MIN_STATES` run in
    parallel chunks (each state's result is the same at any thread count: states do not interact).
    """
    B = Q.shape[0]
    n_chunks = 1 if B < PARALLEL_MIN_STATES else min(B, 4 * numba.get_num_threads())
    out = np.zeros((n_chunks, 2), dtype=np.int64)
    counts = np.zeros((n_chunks, 4))
    if n_chunks == 1:
        _integrate_chunk(Q, QD, TAU, body, water, limits, dt, n_sub, FLOW, method, tol, 0, B, out[0], counts[0])
    else:
        _integrate_parallel(Q, QD, TAU, body, water, limits, dt, n_sub, FLOW, method, tol, out, counts)
    stats += counts.sum(axis=0)[:stats.shape[0]]
    for c in range(n_chunks):
        if out[c, 0] != OK:
            return int(out[c, 0]), int(out[c, 1])
    return OK, -1


PARALLEL_MIN_STATES = 64  # below, threads cost more than they save


@numba.njit(cache=True)
def _integrate_chunk(Q, QD, TAU, body, water, limits, dt, n_sub, FLOW, method, tol, lo, hi, out, counts):
    """`batch_integrate` on states lo..hi: out gets (status, first failing index), counts the stats."""
    rec = body[0]
    work = make_work()
    h = dt / n_sub
    out[0], out[1] = OK, -1
    for b in range(lo, hi):
        q, v, tau = Q[b], QD[b], TAU[b]
        if not (_all_finite(q) and _all_finite(v) and _all_finite(tau)):
            out[0], out[1] = NONFINITE, b
            break
        if limits and not _enforce_limits(q, v, rec, work):
            out[0], out[1] = SINGULAR, b
            break
        work.meta[0] = 0.0
        work.meta[1] = h
        for i in range(3):
            work.flow[i] = FLOW[b, i]
        t = 0.0
        steps = 0
        status = OK
        method_now, h_now = method, h  # this state's (a stalled ROSW interval goes on in RK4)
        while dt - t > 1e-9 * h_now:
            h_try = fit_step(work.meta[1], dt - t) if method_now == ROSW else min(h_now, dt - t)
            status, taken = advance(q, v, tau, rec, water, limits, h_try, work, method_now, tol)
            if status != OK:
                break
            t += taken
            steps += 1
            method_now, h_now, stalled = carry_on(steps, method_now, h_now, work.stats)
            if stalled:
                status = STALLED
                break
        if status != OK:
            out[0], out[1] = status, b
            break
    for i in range(4):
        counts[i] += work.stats[i]


@numba.njit(cache=True, parallel=True)
def _integrate_parallel(Q, QD, TAU, body, water, limits, dt, n_sub, FLOW, method, tol, out, counts):
    B, n_chunks = Q.shape[0], out.shape[0]
    for c in numba.prange(n_chunks):
        _integrate_chunk(Q, QD, TAU, body, water, limits, dt, n_sub, FLOW, method, tol, c * B // n_chunks,
                         (c + 1) * B // n_chunks, out[c], counts[c])


# ---- batched accessors: one loop each over the generated single-state kernels; body the (1,) BODY record ----

@numba.njit(cache=True)
def batch_fk(Q, body, out):
    rec = body[0]
    for b in range(Q.shape[0]):
        gen.fk(Q[b], rec, out[b])


@numba.njit(cache=True)
def batch_tip_jacobian(Q, body, out):
    rec = body[0]
    for b in range(Q.shape[0]):
        gen.tip_jacobian(Q[b], rec, out[b])


@numba.njit(cache=True)
def batch_inertia(Q, body, out):
    rec = body[0]
    for b in range(Q.shape[0]):
        inertia(Q[b], rec, out[b])


@numba.njit(cache=True)
def batch_coriolis(Q, QD, body, out):
    rec = body[0]
    for b in range(Q.shape[0]):
        gen.coriolis(Q[b], QD[b], rec, out[b])


@numba.njit(cache=True)
def batch_gravity(Q, body, out):
    rec = body[0]
    for b in range(Q.shape[0]):
        gen.gravity(Q[b], rec, out[b])


@numba.njit(cache=True)
def batch_bias(Q, QD, body, out):
    rec = body[0]
    for b in range(Q.shape[0]):
        gen.bias(Q[b], QD[b], rec, out[b])


@numba.njit(cache=True)
def batch_energy(Q, QD, body, out):
    """out[b] = (kinetic, gravitational potential): the generated energy with the buoyancy force zero."""
    rec = body[0]
    dry = np.zeros((W_ROWS, NM))
    for b in range(Q.shape[0]):
        out[b, 0], out[b, 1] = gen.energy(Q[b], QD[b], rec, dry)


@numba.njit(cache=True)
def batch_water(Q, QD, body, out_force, out_potential):
    rec = body[0]
    w = rec.w
    jac = np.empty((NM, 3, N))
    pos = np.empty((NM, 3))
    for b in range(Q.shape[0]):
        water_force(Q[b], QD[b], rec, jac, pos, out_force[b])
        e = 0.0
        for m in range(NM):
            e -= w[0, m] * submerged_height(pos[m, 2], w[3, m])
        out_potential[b] = e


@numba.njit(cache=True)
def batch_mass_points(Q, body, pos, jac):
    rec = body[0]
    for b in range(Q.shape[0]):
        gen.mass_positions(Q[b], rec, pos[b])
        gen.mass_jacobians(Q[b], rec, jac[b])

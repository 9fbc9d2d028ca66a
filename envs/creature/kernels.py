"""Batched numba kernels: forward dynamics, water forces, energy and the fixed-step integrator.

Pure functions of (state, parameters): the single env and a batch of 4096 run the same code path. Every
batch kernel takes states as (B, n) float64 arrays and returns a status code instead of raising, because
numba kernels cannot raise rich errors cheaply: ``OK``, ``NONFINITE`` (an input holds NaN/inf) or
``SINGULAR`` (D(q) is not positive definite), together with the offending batch index.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import _generated as gen

N = gen.N_DOF
NM = gen.N_MASSES
OK, NONFINITE, SINGULAR = 0, 1, 2
_PD_RTOL = 1e-12  # a Cholesky pivot below this fraction of its diagonal counts as singular


@numba.njit(cache=True)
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
def inertia(q: np.ndarray, p: np.ndarray, arm: np.ndarray, D: np.ndarray) -> None:
    """D(q) plus the diagonal armature."""
    gen.mass_matrix(q, p, D)
    for i in range(N):
        D[i, i] += arm[i]


@numba.njit(cache=True)
def water_force(q, qd, p, w, jac, out) -> None:
    """Generalized buoyancy + drag force: sum_b J_b^T F_b, F_b = buoy_b e_z - (lin_b + quad_b |v_b|) v_b."""
    gen.mass_jacobians(q, p, jac)
    for i in range(N):
        out[i] = 0.0
    for b in range(NM):
        v0 = 0.0
        v1 = 0.0
        v2 = 0.0
        for k in range(N):
            v0 += jac[b, 0, k] * qd[k]
            v1 += jac[b, 1, k] * qd[k]
            v2 += jac[b, 2, k] * qd[k]
        c = w[1, b] + w[2, b] * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        f0 = -c * v0
        f1 = -c * v1
        f2 = w[0, b] - c * v2
        for k in range(N):
            out[k] += jac[b, 0, k] * f0 + jac[b, 1, k] * f1 + jac[b, 2, k] * f2


@numba.njit(cache=True)
def accel(q, qd, tau, p, arm, w, water, out) -> bool:
    """qdd = D^-1 (tau + Q_water - C qd - g) by the generated sparse LDL^T. False if D is singular."""
    if water:
        return gen.forward_dynamics_wet(q, qd, tau, p, arm, w, out)
    return gen.forward_dynamics(q, qd, tau, p, arm, out)


@numba.njit(cache=True)
def locked_accel(q, qd, tau, p, arm, w, water, lock, out) -> bool:
    """Acceleration with the coordinates in ``lock`` held still (qdd_i = 0): solves D_ff qdd_f = h_f."""
    any_lock = False
    for i in range(N):
        any_lock |= lock[i]
    if not any_lock:
        return accel(q, qd, tau, p, arm, w, water, out)
    if water:
        return gen.forward_dynamics_wet_locked(q, qd, tau, p, arm, w, lock, out)
    return gen.forward_dynamics_locked(q, qd, tau, p, arm, lock, out)


@numba.njit(cache=True)
def kinetic_potential(q, qd, p, arm, w, water, pos):
    """(kinetic, potential) energy in J; the potential includes buoyancy's when water is on."""
    kin, pot = gen.energy(q, qd, p, arm, w)
    if not water:  # take buoyancy's potential back out
        gen.mass_positions(q, p, pos)
        for b in range(NM):
            pot += w[0, b] * pos[b, 2]
    return kin, pot


@numba.njit(cache=True)
def forward_dynamics_one(q, qd, tau, theta):
    """Single-state rigid-body fast path: few arguments, since numba's dispatch costs ~0.15 us each."""
    if not (_all_finite(q) and _all_finite(qd) and _all_finite(tau)):
        raise ValueError("q, qd or tau contains NaN or inf")
    p, arm, _ = unpack(theta)
    out = np.empty(N)
    if not gen.forward_dynamics(q, qd, tau, p, arm, out):
        raise ValueError("mass matrix D(q) is singular (the report's mass model is, at q7 = 0)")
    return out


@numba.njit(cache=True)
def unpack(theta):
    """theta = (rigid params, armature, water arrays) packed flat, see `pack`."""
    n_p = theta.shape[0] - N - 3 * NM
    return theta[:n_p], theta[n_p:n_p + N], theta[n_p + N:].reshape((3, NM))


def pack(p: np.ndarray, arm: np.ndarray, w: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.concatenate([p, arm, w.ravel()]), dtype=np.float64)


@numba.njit(cache=True)
def batch_forward_dynamics(Q, QD, TAU, p, arm, w, water, out):
    for b in range(Q.shape[0]):
        if not (_all_finite(Q[b]) and _all_finite(QD[b]) and _all_finite(TAU[b])):
            return NONFINITE, b
        if not accel(Q[b], QD[b], TAU[b], p, arm, w, water, out[b]):
            return SINGULAR, b
    return OK, -1


@numba.njit(cache=True)
def _enforce_limits(q, qd, lo, hi, p, arm, D, Minv, e) -> bool:
    """Clamp q into [lo, hi] with plastic impacts on the blocked coordinates. False if D is singular."""
    hit = False
    for i in range(N):
        if q[i] < lo[i] or q[i] > hi[i]:
            hit = True
    if not hit:
        return True
    for i in range(N):
        q[i] = min(max(q[i], lo[i]), hi[i])
    inertia(q, p, arm, D)
    if not cholesky_factor(D):
        return False
    # Plastic impulse along each blocked coordinate i: dqd = -(qd_i / Minv_ii) Minv e_i, after which qd_i = 0
    # and the kinetic energy dropped by qd_i^2 / (2 Minv_ii). Gauss-Seidel passes settle coupled contacts.
    # Minv e_i comes from the one factorization, for the blocked columns only.
    have = np.zeros(N, dtype=np.bool_)
    for _ in range(4):
        for i in range(N):
            if (q[i] <= lo[i] and qd[i] < 0.0) or (q[i] >= hi[i] and qd[i] > 0.0):
                if not have[i]:
                    for k in range(N):
                        e[k] = 1.0 if k == i else 0.0
                    cholesky_back(D, e, Minv[:, i])
                    have[i] = True
                lam = qd[i] / Minv[i, i]
                for k in range(N):
                    qd[k] -= lam * Minv[k, i]
                qd[i] = 0.0
    return True


@numba.njit(cache=True)
def _rk4(q0, v0, tau, p, arm, w, water, lock, hs, k1, k2, k3, k4, qa, va, q, v) -> bool:
    """One RK4 substep from (q0, v0) into (q, v), with the coordinates in ``lock`` held still.

    k1 must already hold the acceleration at (q0, v0) (with the same locks).
    """
    ok = True
    for i in range(N):
        qa[i] = q0[i] + 0.5 * hs * v0[i]
        va[i] = v0[i] + 0.5 * hs * k1[i]
    ok &= locked_accel(qa, va, tau, p, arm, w, water, lock, k2)
    for i in range(N):
        qa[i] = q0[i] + 0.5 * hs * (v0[i] + 0.5 * hs * k1[i])
        va[i] = v0[i] + 0.5 * hs * k2[i]
    ok &= locked_accel(qa, va, tau, p, arm, w, water, lock, k3)
    for i in range(N):
        qa[i] = q0[i] + hs * (v0[i] + 0.5 * hs * k2[i])
        va[i] = v0[i] + hs * k3[i]
    ok &= locked_accel(qa, va, tau, p, arm, w, water, lock, k4)
    for i in range(N):
        # q' = v, so the q-stage slopes are v, v + hs/2 k1, v + hs/2 k2, v + hs k3
        q[i] = q0[i] + hs * (v0[i] + hs * (k1[i] + k2[i] + k3[i]) / 6.0)
        v[i] = v0[i] + hs * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0
    return ok


@numba.njit(cache=True)
def make_work():
    """Scratch buffers for `integrate_one` (allocate once per batch call, reuse for every state)."""
    return (np.empty((N, N)), np.empty((N, N)), np.empty(N), np.empty((NM, 3)), np.empty(N), np.empty(N),
            np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.zeros(N, dtype=np.bool_))


@numba.njit(cache=True)
def integrate_one(q, v, tau, p, arm, w, water, lo, hi, limits, dt, n_sub, work) -> int:
    """Advance one state (q, v) in place by dt with n_sub RK4 substeps, tau held constant. Returns a status.

    Joint limits (when ``limits``): a coordinate that starts a substep on its limit and would leave it is
    held there (its row and column drop out of D qdd = h) and the substep is redone if one left anyway;
    a coordinate that arrives at a limit is clamped with a plastic impulse. Then the energy guard: with tau
    constant over a substep its work is exactly tau . dq and drag only dissipates, so the mechanical
    energy may not exceed E_start + tau . dq. RK4's truncation error (about 1e-9 of E per substep) could
    break that, so any excess is taken from the kinetic energy by scaling qd: the integrator never
    creates energy.
    """
    D, Minv, e, pos, k1, k2, k3, k4, qa, va, q0, v0, lock = work
    if not (_all_finite(q) and _all_finite(v) and _all_finite(tau)):
        return NONFINITE
    hs = dt / n_sub
    kin, pot = kinetic_potential(q, v, p, arm, w, water, pos)
    for _ in range(n_sub):
        e_start = kin + pot
        for i in range(N):  # explicit loops: numba's slice assignment costs ~30 ns a call here
            q0[i] = q[i]
            v0[i] = v[i]
            lock[i] = False
        ok = accel(q0, v0, tau, p, arm, w, water, k1)
        if limits:
            any_lock = False
            for i in range(N):
                if (q0[i] <= lo[i] and v0[i] <= 0.0 and k1[i] < 0.0) or (
                        q0[i] >= hi[i] and v0[i] >= 0.0 and k1[i] > 0.0):
                    lock[i] = True
                    v0[i] = 0.0
                    any_lock = True
            if any_lock:
                ok &= locked_accel(q0, v0, tau, p, arm, w, water, lock, k1)
        ok &= _rk4(q0, v0, tau, p, arm, w, water, lock, hs, k1, k2, k3, k4, qa, va, q, v)
        if limits:
            redo = False
            for i in range(N):
                if (q[i] < lo[i] and q0[i] <= lo[i]) or (q[i] > hi[i] and q0[i] >= hi[i]):
                    lock[i] = True  # started on the limit and left it: hold it instead
                    v0[i] = 0.0
                    redo = True
            if redo:
                ok &= locked_accel(q0, v0, tau, p, arm, w, water, lock, k1)
                ok &= _rk4(q0, v0, tau, p, arm, w, water, lock, hs, k1, k2, k3, k4, qa, va, q, v)
            ok &= _enforce_limits(q, v, lo, hi, p, arm, D, Minv, e)
        if not ok:
            return SINGULAR
        done = 0.0
        for i in range(N):
            done += tau[i] * (q[i] - q0[i])
        kin, pot = kinetic_potential(q, v, p, arm, w, water, pos)
        excess = kin + pot - (e_start + done)
        if excess > 0.0:
            scale = math.sqrt((kin - excess) / kin) if kin > excess else 0.0
            for i in range(N):
                v[i] *= scale
            kin *= scale * scale
    if not (_all_finite(q) and _all_finite(v)):
        return NONFINITE
    return OK


@numba.njit(cache=True)
def batch_integrate(Q, QD, TAU, p, arm, w, water, lo, hi, limits, dt, n_sub, Qout, QDout):
    """`integrate_one` for every state: (Qout, QDout) = state after dt. Returns (status, batch index)."""
    work = make_work()
    for b in range(Q.shape[0]):
        Qout[b] = Q[b]
        QDout[b] = QD[b]
        status = integrate_one(Qout[b], QDout[b], TAU[b], p, arm, w, water, lo, hi, limits, dt, n_sub, work)
        if status != OK:
            return status, b
    return OK, -1


# ---- batched accessors: one loop each over the generated single-state kernels ----

@numba.njit(cache=True)
def batch_fk(Q, p, out):
    for b in range(Q.shape[0]):
        gen.fk(Q[b], p, out[b])


@numba.njit(cache=True)
def batch_tip_jacobian(Q, p, out):
    for b in range(Q.shape[0]):
        gen.tip_jacobian(Q[b], p, out[b])


@numba.njit(cache=True)
def batch_inertia(Q, p, arm, out):
    for b in range(Q.shape[0]):
        inertia(Q[b], p, arm, out[b])


@numba.njit(cache=True)
def batch_coriolis(Q, QD, p, out):
    for b in range(Q.shape[0]):
        gen.coriolis(Q[b], QD[b], p, out[b])


@numba.njit(cache=True)
def batch_gravity(Q, p, out):
    for b in range(Q.shape[0]):
        gen.gravity(Q[b], p, out[b])


@numba.njit(cache=True)
def batch_bias(Q, QD, p, out):
    for b in range(Q.shape[0]):
        gen.bias(Q[b], QD[b], p, out[b])


@numba.njit(cache=True)
def batch_energy(Q, QD, p, arm, out):
    """out[b] = (kinetic, gravitational potential): the generated energy with the buoyancy force zero."""
    dry = np.zeros((3, NM))
    for b in range(Q.shape[0]):
        out[b, 0], out[b, 1] = gen.energy(Q[b], QD[b], p, arm, dry)


@numba.njit(cache=True)
def batch_water(Q, QD, p, w, out_force, out_potential):
    jac = np.empty((NM, 3, N))
    pos = np.empty((NM, 3))
    for b in range(Q.shape[0]):
        water_force(Q[b], QD[b], p, w, jac, out_force[b])
        gen.mass_positions(Q[b], p, pos)
        e = 0.0
        for m in range(NM):
            e -= w[0, m] * pos[m, 2]
        out_potential[b] = e


@numba.njit(cache=True)
def batch_mass_points(Q, p, pos, jac):
    for b in range(Q.shape[0]):
        gen.mass_positions(Q[b], p, pos[b])
        gen.mass_jacobians(Q[b], p, jac[b])

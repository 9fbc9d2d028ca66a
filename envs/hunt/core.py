"""The hunt as pure, batched functions: one fused numba step serves one env and 4096.

State lives in a numpy structured array (one record per env, see `state_dtype`); parameters in flat float
arrays built once per config (`pack`). `step` advances every env by one control period: action ->
generalized force (torque mode, or velocity mode's computed-torque loop on D, C, g), physics
(`envs.creature.kernels.advance`: `HuntConfig.physics_substeps` RK4 steps, contacts located inside them)
with captures along the integrated tip path (`envs.world.insects.capture_segment`), insects
(`envs.world.insects.move_one`), eyes
(`envs.world.measure.measure_one`), rewards and the observation. Random draws never happen here: the
caller passes each env's pixel noise, drawn from that env's own Generator.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from envs.creature import _generated as gen
from envs.creature import kernels as CK
from envs.world.insects import capture_segment, move_one
from envs.world.measure import measure_one
from envs.world.optics import stereo_point

from . import layout
from .config import HuntConfig
from .layout import N_DOF, PROPRIO, SLOT_FEATURES, SLOT_STATE  # noqa: F401  (PROPRIO: re-exported)

N = N_DOF

# indices into the scalar parameter vector P
(P_DT, P_NSUB, P_VEL_MODE, P_KV, P_REFRACT, P_NW, P_F, P_C, P_RES, P_BASE, P_EYE_H, P_QUANT, P_ARENA,
 P_HLO, P_HHI, P_LEAVE, P_CAPR, P_STRIKE, P_WCAP, P_WAPP, P_WEN, P_WMISS, P_GAMMA, P_SPARSE, P_OBS,
 P_WATER, P_VSCALE, P_VSUB, P_NP) = range(29)
OBS_FEATURES, OBS_PIXELS, OBS_STATE = 0.0, 1.0, 2.0

# reward terms, in this order, in the (B, 4) reward array
REWARD_TERMS = ("reward_capture", "reward_approach", "reward_energy", "reward_miss")
# per-env episode statistics, in this order, in each record's ``stats`` field
STATS = ("captures", "insects_spawned", "insects_left", "insects_lost", "energy", "first_capture_step",
         "reward")


@numba.njit(cache=True)
def _write_stats(s):
    st = s.stats
    st[0], st[1], st[2], st[3] = s.captures, s.spawned, s.left, s.lost
    st[4], st[5], st[6] = s.energy, s.first_capture_t, s.reward


def state_dtype(K: int) -> np.dtype:
    """One env's record. Flags are uint8 (numba's records hold no nested bool arrays)."""
    return np.dtype([
        ("q", "f8", (N,)), ("qd", "f8", (N,)), ("tau", "f8", (N,)),
        ("pos", "f8", (K, 3)), ("vel", "f8", (K, 3)), ("alive", "u1", (K,)),
        ("uv", "f8", (K, 4)), ("vis", "u1", (K,)), ("flow", "f8", (K, 4)), ("dist", "f8", (K, 2)),
        ("tip", "f8", (3,)), ("t", "i8"), ("spawned", "i8"), ("captures", "i8"), ("lost", "i8"),
        ("energy", "f8"), ("strike", "u1"), ("strike_caught", "u1"), ("phi", "f8"), ("first_capture_t", "i8"),
        ("left", "i8"), ("reward", "f8"),
        ("stats", "f8", (len(STATS),)),  # the STATS, contiguous, so Python reads them in one call
    ])


def pack(cfg: HuntConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P scalars, L limits (4, 7): tau, velocity, q_lower, q_upper, theta creature params)."""
    w, e, c = cfg.world, cfg.eye, cfg.creature
    P = np.zeros(P_NP)
    P[P_DT], P[P_NSUB] = cfg.control_dt, cfg.physics_substeps
    P[P_VEL_MODE], P[P_KV] = cfg.action_mode == "velocity", cfg.velocity_gain
    P[P_REFRACT], P[P_NW] = w.refraction, w.n_water
    P[P_F], P[P_C], P[P_RES] = e.focal_px(), 0.5 * e.resolution, e.resolution
    P[P_BASE], P[P_EYE_H], P[P_QUANT] = e.baseline, e.eye_height, e.quantize
    P[P_ARENA], (P[P_HLO], P[P_HHI]) = w.arena_half_width, w.insect_height
    P[P_LEAVE], P[P_CAPR] = w.boundary == "leave", w.capture_radius
    P[P_STRIKE] = cfg.strike_threshold
    P[P_WCAP], P[P_WAPP], P[P_WEN], P[P_WMISS] = cfg.w_capture, cfg.w_approach, cfg.w_energy, cfg.w_miss
    P[P_GAMMA], P[P_SPARSE] = cfg.gamma, cfg.reward_mode == "sparse"
    P[P_OBS] = {"features": OBS_FEATURES, "pixels": OBS_PIXELS, "state": OBS_STATE}[cfg.obs_mode]
    P[P_WATER] = c.has_water
    P[P_VSCALE] = max(w.speed[1], w.climb_speed, 0.05)
    P[P_VSUB] = cfg.velocity_substeps
    L = np.array([cfg.tau_limit, cfg.velocity_limit, c.q_lower, c.q_upper], dtype=np.float64)
    theta = CK.pack(c.rigid_vector(), c.armature_vector(), c.water_arrays())
    return P, L, theta


def obs_size(cfg: HuntConfig) -> int:
    return layout.obs_size(cfg.obs_mode, cfg.world.max_insects)


@numba.njit(cache=True)
def _eyes(q, p, P, pos_buf, out):
    """Eye positions (2, 3): first tongue joint = body centre (mass point 0) + a4, then +-baseline/2 in y."""
    gen.mass_positions(q, p, pos_buf)
    for e in range(2):
        out[e, 0] = pos_buf[0, 0]
        out[e, 1] = pos_buf[0, 1] + (e - 0.5) * P[P_BASE]
        out[e, 2] = pos_buf[0, 2] + p[4] + P[P_EYE_H]


@numba.njit(cache=True)
def _potential(pos, alive, tip):
    """Phi = -(distance from the tip to the nearest live insect), 0 when none is left."""
    best = -1.0
    for k in range(alive.shape[0]):
        if alive[k]:
            d = math.sqrt((pos[k, 0] - tip[0]) ** 2 + (pos[k, 1] - tip[1]) ** 2 + (pos[k, 2] - tip[2]) ** 2)
            if best < 0.0 or d < best:
                best = d
    return 0.0 if best < 0.0 else -best


@numba.njit(cache=True)
def _observe(q, qd, pos, vel, alive, uv, vis, flow, dist, t, strike, strike_caught, P, L, eyes, noise, obs,
             buf):
    """Measure through the eyes, then write the observation row (features / state / proprioception).

    Record fields come in as arrays: numba rebuilds a nested array's view on every record access.
    """
    K = alive.shape[0]
    uv_old, vis_old, front, key, order, point = buf
    uv_old[:] = uv
    vis_old[:] = vis
    measure_one(eyes, pos, alive, noise, P[P_QUANT] > 0.5, P[P_NW], P[P_REFRACT] > 0.5, P[P_F], P[P_C],
                P[P_RES], uv, vis, dist, front)
    inv_dt = 1.0 / P[P_DT]
    for k in range(K):
        both = vis_old[k] and vis[k] and t > 0
        for j in range(4):
            flow[k, j] = (uv[k, j] - uv_old[k, j]) * inv_dt if both else 0.0
    mode = P[P_OBS]
    f, c, base, nw = P[P_F], P[P_C], P[P_BASE], P[P_NW]
    # sort slots nearest first: by stereo range (constant-corrected) for features, true range for state
    for k in range(K):
        order[k] = k
        key[k] = np.inf
        if mode == OBS_STATE:
            if alive[k]:
                key[k] = math.sqrt((pos[k, 0] - eyes[0, 0]) ** 2 + (pos[k, 1] - eyes[0, 1]) ** 2
                                   + (pos[k, 2] - eyes[0, 2]) ** 2)
        elif vis[k] and stereo_point(uv[k], eyes[0], f, c, base, nw, True, point):
            key[k] = math.sqrt((point[0] - eyes[0, 0]) ** 2 + (point[1] - eyes[0, 1]) ** 2
                               + (point[2] - eyes[0, 2]) ** 2)
    for i in range(1, K):  # insertion sort, K <= 8 or so
        j = i
        while j > 0 and key[order[j]] < key[order[j - 1]]:
            order[j], order[j - 1] = order[j - 1], order[j]
            j -= 1
    col = 0
    if mode == OBS_FEATURES:
        fs = 1.0 / P[P_RES]  # flow of one image width per second -> 1
        for i in range(K):
            k = order[i]
            layout.encode_features_slot(obs, col, uv[k], flow[k], vis[k], c, fs)
            col += SLOT_FEATURES
    elif mode == OBS_STATE:
        for i in range(K):
            k = order[i]
            layout.encode_state_slot(obs, col, pos[k], vel[k], alive[k], P[P_ARENA], P[P_HLO], P[P_HHI],
                                     P[P_VSCALE])
            col += SLOT_STATE
    layout.encode_proprio(obs, col, q, qd, strike, strike_caught, L[2], L[3], L[1])


@numba.njit(cache=True)
def _obs_buffers(K):
    return (np.empty((K, 4)), np.empty(K, dtype=np.uint8), np.empty(K, dtype=np.bool_), np.empty(K),
            np.empty(K, dtype=np.int64), np.empty(3))


@numba.njit(cache=True)
def observe(S, noise, P, L, theta, obs):
    """Observation of freshly reset envs (t = 0: no flow yet); also sets the tip, potential and count."""
    p, arm, w = CK.unpack(theta)
    K = S[0].alive.shape[0]
    eyes = np.empty((2, 3))
    pos_buf = np.empty((2, 3))
    T = np.empty((4, 4))
    buf = _obs_buffers(K)
    for b in range(S.shape[0]):
        s = S[b]
        q, pos, alive, tip = s.q, s.pos, s.alive, s.tip
        gen.fk(q, p, T)
        tip[:] = T[:3, 3]
        s.phi = _potential(pos, alive, tip)
        s.left = np.sum(alive)
        _write_stats(s)
        _eyes(q, p, P, pos_buf, eyes)
        _observe(q, s.qd, pos, s.vel, alive, s.uv, s.vis, s.flow, s.dist, s.t, s.strike, s.strike_caught, P, L,
                 eyes, noise[b], obs[b], buf)


@numba.njit(cache=True)
def _computed_torque(q, qd, action, P, L, p, arm, w, D, h, jac, pos, tau, scratch):
    """tau = D(q) K_v (qd* - qd) + C qd + g - Q_water, clipped to the actuator limits (velocity mode).

    The creature knows its own body in water: buoyancy, and the drag that matters for its light tongue.
    """
    CK.inertia(q, p, arm, D)
    gen.bias(q, qd, p, h)
    if P[P_WATER] > 0.5:
        CK.water_force(q, qd, p, w, jac, pos, scratch)
        for i in range(N):
            h[i] -= scratch[i]
    for i in range(N):
        acc = 0.0
        for j in range(N):
            target = min(max(action[j], -1.0), 1.0) * L[1, j]
            acc += D[i, j] * P[P_KV] * (target - qd[j])
        tau[i] = min(max(acc + h[i], -L[0, i]), L[0, i])


@numba.njit(cache=True)
def _tip_at(q0, v0, q1, v1, h, frac, p, qa, T, out):
    """Tip position at fraction ``frac`` of an integrator step, from the step's Hermite dense output."""
    for i in range(N):
        qa[i] = CK.hermite(q0[i], v0[i], q1[i], v1[i], h, frac)
    gen.fk(qa, p, T)
    for i in range(3):
        out[i] = T[i, 3]


@numba.njit(cache=True)
def _hunt_physics(q, qd, tau, t_start, duration, h, P, L, p, arm, w, pos, vel, alive, caught, work, path):
    """Integrate (q, qd) for ``duration`` s from t_start (s into the control period) with tau held, in RK4
    steps of at most h, and catch along the way: every step's tip path (its Hermite dense output, in
    straight pieces of at most PATH_PIECE) is checked against the insects flying at pos + vel t.
    Returns (status, captures)."""
    qa, T, tip_a, tip_b, tip_m, tip_e = path
    q0, v0, v_end = work[CK.WORK_Q0], work[CK.WORK_V0], work[CK.WORK_V_END]
    work[CK.WORK_META][0] = 0.0
    water = P[P_WATER] > 0.5
    radius = P[P_CAPR]
    t = 0.0
    n = 0
    gen.fk(q, p, T)
    for i in range(3):
        tip_a[i] = T[i, 3]
    while duration - t > 1e-9 * h:
        status, taken = CK.advance(q, qd, tau, p, arm, w, water, L[2], L[3], True, min(h, duration - t), work)
        if status != CK.OK:
            return status, n
        # the step's tip path: its length through the midpoint, then that many straight pieces
        _tip_at(q0, v0, q, v_end, taken, 0.5, p, qa, T, tip_m)
        gen.fk(q, p, T)
        length = 0.0
        length2 = 0.0
        for i in range(3):
            tip_e[i] = T[i, 3]
            length += (tip_m[i] - tip_a[i]) ** 2
            length2 += (tip_e[i] - tip_m[i]) ** 2
        pieces = 1 + int((math.sqrt(length) + math.sqrt(length2)) / PATH_PIECE)
        ta = t_start + t
        for j in range(1, pieces + 1):
            if j == pieces:
                for i in range(3):
                    tip_b[i] = tip_e[i]
            else:
                _tip_at(q0, v0, q, v_end, taken, j / pieces, p, qa, T, tip_b)
            tb = t_start + t + taken * j / pieces
            n += capture_segment(pos, vel, alive, ta, tb, tip_a, tip_b, radius, caught)
            ta = tb
            for i in range(3):
                tip_a[i] = tip_b[i]
        t += taken
    return CK.OK, n


PATH_PIECE = 0.002  # m: longest straight piece of the tip path that capture checks


@numba.njit(cache=True)
def _step_one(s, action, noise, P, L, p, arm, w, obs, rew, work, buf, scratch) -> int:
    """One env's control period (see `step`). Returns a creature-kernel status."""
    D, h, tau, q_old, T, eyes, pos_buf, lost, caught, jac, path = scratch
    K = noise.shape[0]
    dt = P[P_DT]
    # work on contiguous copies: numba types record fields as any-layout arrays, which cost more in the
    # hot loops; they are written back at the end
    q, qd, pos, vel, alive, tip = s.q.copy(), s.qd.copy(), s.pos.copy(), s.vel.copy(), s.alive.copy(), s.tip.copy()
    for i in range(N):
        if not math.isfinite(action[i]):
            return CK.NONFINITE
    # action -> generalized force, within the actuator limits, then physics; the sticky tip catches
    # along its integrated path while the insects fly straight (they turn only at the step's end)
    for k in range(K):
        caught[k] = False
    hs = dt / P[P_NSUB]
    q0 = q.copy()
    e_step = 0.0
    n_caught = 0
    if P[P_VEL_MODE] > 0.5:
        # velocity mode: the computed-torque loop runs at its own rate, tau recomputed every 1/n_loop of
        # the step (a 50 Hz zero-order hold is too slow for the featherweight tongue joints)
        n_loop = int(P[P_VSUB])
        for j in range(n_loop):
            _computed_torque(q, qd, action, P, L, p, arm, w, D, h, jac, pos_buf, tau, q_old)
            q_old[:] = q
            status, got = _hunt_physics(q, qd, tau, j * dt / n_loop, dt / n_loop, hs, P, L, p, arm, w, pos, vel,
                                        alive, caught, work, path)
            if status != CK.OK:
                return status
            n_caught += got
            for i in range(N):
                e_step += abs(tau[i] * (q[i] - q_old[i]))
    else:
        for i in range(N):
            tau[i] = min(max(action[i], -1.0), 1.0) * L[0, i]
        status, n_caught = _hunt_physics(q, qd, tau, 0.0, dt, hs, P, L, p, arm, w, pos, vel, alive, caught,
                                         work, path)
        if status != CK.OK:
            return status
        for i in range(N):
            e_step += abs(tau[i] * (q[i] - q0[i]))
    s.tau[:] = tau
    s.energy += e_step
    gen.fk(q, p, T)
    for i in range(3):
        tip[i] = T[i, 3]
    # the insects left fly on
    s.lost += move_one(pos, vel, alive, dt, P[P_ARENA], P[P_HLO], P[P_HHI], P[P_LEAVE] > 0.5, lost)
    if n_caught > 0 and s.captures == 0:
        s.first_capture_t = s.t + 1
    s.captures += n_caught
    left = 0
    for k in range(K):
        left += alive[k]
    s.left = left
    # strikes: the tongue going out past the threshold and back; a strike that caught nothing is a miss
    miss = False
    out = q[6] > P[P_STRIKE]
    if out and not s.strike:
        s.strike = 1
        s.strike_caught = 0
    if s.strike and n_caught > 0:
        s.strike_caught = 1
    if s.strike and not out:
        miss = not s.strike_caught
        s.strike = 0
    s.t += 1
    # rewards
    phi_new = _potential(pos, alive, tip)
    r_cap = P[P_WCAP] * n_caught
    if P[P_SPARSE] > 0.5:
        rew[0], rew[1], rew[2], rew[3] = r_cap, 0.0, 0.0, 0.0
    else:
        rew[0] = r_cap
        rew[1] = P[P_WAPP] * (P[P_GAMMA] * phi_new - s.phi)
        rew[2] = -P[P_WEN] * e_step
        rew[3] = -P[P_WMISS] if miss else 0.0
    s.reward = rew[0] + rew[1] + rew[2] + rew[3]
    s.phi = phi_new
    _eyes(q, p, P, pos_buf, eyes)
    _observe(q, qd, pos, vel, alive, s.uv, s.vis, s.flow, s.dist, s.t, s.strike, s.strike_caught, P, L,
             eyes, noise, obs, buf)
    s.q[:], s.qd[:], s.pos[:], s.vel[:], s.alive[:], s.tip[:] = q, qd, pos, vel, alive, tip
    _write_stats(s)
    return CK.OK


@numba.njit(cache=True)
def _scratch(K):
    return (np.empty((N, N)), np.empty(N), np.empty(N), np.empty(N), np.empty((4, 4)), np.empty((2, 3)),
            np.empty((2, 3)), np.empty(K, dtype=np.bool_), np.empty(K, dtype=np.bool_), np.empty((CK.NM, 3, N)),
            (np.empty(N), np.empty((4, 4)), np.empty(3), np.empty(3), np.empty(3), np.empty(3)))


@numba.njit(cache=True)
def _step_range(S, action, noise, P, L, theta, obs, rew, status, lo, hi):
    """Step envs lo..hi-1; status[b] gets each env's code. Returns the first failing env, or -1."""
    p, arm, w = CK.unpack(theta)
    K = noise.shape[1]
    work = CK.make_work()
    buf = _obs_buffers(K)
    scratch = _scratch(K)
    first = -1
    for b in range(lo, hi):
        status[b] = _step_one(S[b], action[b], noise[b], P, L, p, arm, w, obs[b], rew[b], work, buf, scratch)
        if status[b] != CK.OK and first < 0:
            first = b
    return first


@numba.njit(cache=True, parallel=True)
def _step_parallel(S, action, noise, P, L, theta, obs, rew, status, n_chunks):
    B = S.shape[0]
    for c in numba.prange(n_chunks):
        _step_range(S, action, noise, P, L, theta, obs, rew, status, c * B // n_chunks, (c + 1) * B // n_chunks)
    for b in range(B):
        if status[b] != CK.OK:
            return b
    return -1


def step(S: np.ndarray, action: np.ndarray, noise: np.ndarray, P: np.ndarray, L: np.ndarray,
         theta: np.ndarray, obs: np.ndarray, rew: np.ndarray, status: np.ndarray) -> tuple[int, int]:
    """Advance every env by one control period. Returns (status, env index) like the creature kernels.

    action (B, 7) in [-1, 1] (clipped; NaN/inf -> NONFINITE), noise (B, K, 4) px, obs (B, obs_size) out,
    rew (B, 4) out, status (B,) int64 scratch; each env's total reward goes to its ``reward`` field. Large
    batches run in parallel chunks (each with its own scratch buffers); small ones serially, where
    threads would cost more.
    """
    B = S.shape[0]
    if B >= PARALLEL_MIN_BATCH:
        first = _step_parallel(S, action, noise, P, L, theta, obs, rew, status, min(B, 4 * numba.get_num_threads()))
    else:
        first = _step_range(S, action, noise, P, L, theta, obs, rew, status, 0, B)
    return (CK.OK, -1) if first < 0 else (int(status[first]), int(first))


PARALLEL_MIN_BATCH = 64

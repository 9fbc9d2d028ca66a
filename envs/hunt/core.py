"""The hunt as pure, batched functions: one fused numba step serves one env and 4096.

State lives in a numpy structured array (one record per env, see `state_dtype`); a config's parameters in
one `PARAMS` record and the creature's in one `envs.creature.kernels.BODY` record, both built once per config
(`pack`); each state record holds the step's `REWARD` record and the episode's `STATS_RECORD`; the
observation row's layout is `envs.hunt.layout`. The kernels take these records, the env's working copies
(`Env`) and one `Scratch`. `step` advances every env by one control period: action ->
generalized force (torque mode, or velocity mode's computed-torque loop on D, C, g), physics
(`envs.creature.kernels.advance`: `HuntConfig.physics_substeps` RK4 steps, contacts located inside them)
with captures along the integrated tip path (`envs.world.insects.capture_segment`), insects
(`envs.world.insects.move_one`), eyes
(`envs.world.measure.measure_one`), rewards and the observation. Random draws never happen here: the
caller passes each env's pixel noise (and erratic flight's standard normals), drawn from that env's own
Generator.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np
from numba import literal_unroll

from envs.creature import _generated as gen
from envs.creature import kernels as CK
from envs.world.current import CURRENT_ROWS, current_now
from envs.world.debris import drift_debris
from envs.world.insects import (
    EVADE_NOISE,
    FLIGHT,
    Adhesion,
    Insects,
    capture_segment,
    evade_one,
    flight_record,
    move_one,
)
from envs.world.leaves import leaves_now
from envs.world.measure import EYE_RECORD, EyeSight, Scene, Sight, eye_record, flow_one, measure_eyes_one, measure_one
from envs.world.optics import place_eyes, stereo_point
from envs.world.params import MAX_CANOPY, MAX_LEAVES, N_WAVES
from envs.world.reach import head_one
from envs.world.surface import surface_now, wave_omega

from . import layout
from .config import MAX_LAG_FRAMES, REWARD_WEIGHTS, HuntConfig
from .layout import MEAS_FRAMES, N_DOF, PROPRIO, SLOT_FEATURES, SLOT_STATE  # noqa: F401  (PROPRIO: re-exported)

N = N_DOF

OBS_FEATURES, OBS_PIXELS, OBS_STATE, OBS_MEASUREMENTS = 0, 1, 2, 3
PIXEL_NOISE, FLIGHT_NOISE = 4, 3  # columns of a frame's noise per insect: uL, vL, uR, vR px; then x, y, z normals
# evasion: then the escape direction's 2 normals (columns PIXEL_NOISE + FLIGHT_NOISE + 0, 1)
EVASIVE_WIDTH = PIXEL_NOISE + FLIGHT_NOISE + EVADE_NOISE
OBS_CODE = {"features": OBS_FEATURES, "pixels": OBS_PIXELS, "state": OBS_STATE, "measurements": OBS_MEASUREMENTS}

# One config's parameters as the kernels read them (``P.control_dt``, ``P.tau_limit``): one record, built
# by `pack`. A field named like a HuntConfig, WorldParams or EyeParams field is copied from it by name;
# the others are derived in `pack`.
PARAMS = np.dtype([
    ("control_dt", "f8"), ("physics_substeps", "i8"),
    ("integrator", "i8"), ("integrator_tol", "f8"),  # `envs.creature.kernels.RK4` or ROSW, and ROSW's tolerance
    ("velocity_mode", "?"), ("velocity_gain", "f8"), ("velocity_substeps", "i8"),
    ("eye", EYE_RECORD),  # what `envs.world.measure.measure_one` reads
    ("arena_half_width", "f8"), ("insect_height_lo", "f8"), ("insect_height_hi", "f8"), ("leave", "?"),
    ("flight", FLIGHT),  # what `envs.world.insects.move_one` reads
    ("capture_radius", "f8"), ("velocity_scale", "f8"),  # m/s: insect velocity -> state observation
    ("stick_speed", "f8"),  # m/s: the impact a catch needs (`WorldParams.stick_speed`; 0: any touch)
    ("stick_time", "f8"),  # s: the contact a catch needs after it (`WorldParams.stick_time`; 0: none)
    ("strike_threshold", "f8"),
    *[(w, "f8") for w in REWARD_WEIGHTS], ("gamma", "f8"),  # P.w_capture, ...: the reward terms' weights
    ("sparse", "?"), ("obs_mode", "i8"), ("water", "?"),
    ("waves", "?"), ("wave_omega", "f8", (N_WAVES,)),  # a wavy surface (`envs.world.surface`) and its waves' omega
    ("n_leaves", "i8"),  # floating leaves per cell (`WorldParams.n_leaves`; 0: none)
    ("n_canopy", "i8"),  # canopy discs per cell (`WorldParams.n_canopy`; 0: an open sky)
    ("lag", "i8"),  # the eyes' latency in frames (`HuntConfig.lag_frames`; 0: they see the present)
    ("fatigue", "f8"),  # 1/J: stamina spent per joule of work (`HuntConfig.fatigue`; 0: tireless)
    ("current", "?"),  # the water moves (`WorldParams.current`; the state's current record)
    ("current_mass", "f8"),  # kg: the body's (1 + C_a) rho V (`CreatureParams.current_mass`; 0: still water)
    ("n_debris", "i8"),  # floating lookalikes (`WorldParams.n_debris`, `envs.world.debris`; 0: none)
    ("tau_limit", "f8", (N,)), ("velocity_limit", "f8", (N,)),  # the joint limits: the BODY record's q_lower/q_upper
])

# reward terms: one field reward_<term> each in the state's reward record (the info keys, in this order), one
# per HuntConfig weight w_<term>; `_step_one` writes them, `_total_reward` sums them
REWARD = np.dtype([("reward_" + w.removeprefix("w_"), "f8") for w in REWARD_WEIGHTS])
REWARD_TERMS = REWARD.names
SHAPING_TERMS = tuple(t for t in REWARD_TERMS if t != "reward_capture")  # what reward_mode="sparse" zeroes
# per-env episode statistics, in each state record's ``stats`` record (contiguous: Python reads them in one
# call)
STATS_RECORD = np.dtype([("captures", "f8"), ("insects_spawned", "f8"), ("insects_left", "f8"),
                         ("insects_lost", "f8"), ("energy", "f8"), ("first_capture_step", "f8"), ("reward", "f8"),
                         ("value_caught", "f8"), ("value_spawned", "f8"), ("exhausted", "f8"),
                         ("debris_taken", "f8")])
STATS = STATS_RECORD.names
# per-env integrator record: ROSW's first step of a control period (s; 0: none yet, then
# control_dt / physics_substeps), the size the controller found for the last period's first step (the torque
# jumps there: the muscles' fast modes start anew, so the step that fits a period's start is smaller than the
# one its end reached), and the episode's
# counters of integrator steps, forward-dynamics evaluations, rejected steps and control intervals whose crawling
# ROSW steps RK4 finished (`envs.creature.kernels.carry_on`; benchmarks read them)
PHYSICS_RECORD = np.dtype([("h_start", "f8"), ("steps", "f8"), ("evaluations", "f8"), ("rejected", "f8"),
                           ("fallbacks", "f8")])


@numba.njit(cache=True)
def _total_reward(rew, sparse):
    """The sum of the REWARD record's terms, in order; ``sparse`` first zeroes the SHAPING_TERMS."""
    if sparse:
        for name in literal_unroll(SHAPING_TERMS):
            rew[name] = 0.0
    total = -0.0  # the additive identity: total is exactly the terms' left-to-right sum
    for name in literal_unroll(REWARD_TERMS):
        total += rew[name]
    return total


@numba.njit(cache=True)
def _write_stats(s):
    st = s.stats
    st.captures, st.insects_spawned, st.insects_left, st.insects_lost = s.captures, s.spawned, s.left, s.lost
    st.energy, st.first_capture_step, st.reward = s.energy, s.first_capture_t, s.reward
    st.value_caught, st.value_spawned, st.exhausted = s.value_caught, s.value_spawned, s.tired
    st.debris_taken = s.debris_taken


def state_dtype(K: int, frames: int = 0) -> np.dtype:
    """One env's record. Flags are uint8 (numba's records hold no nested bool arrays). ``frames``: the
    measurements observation's frames (`history_frames`); 0 leaves the other modes' records without them.
    The leaves' and the latency ring's sizes are fixed (`MAX_LEAVES`, `MAX_LAG_FRAMES`): one record type, so
    one compiled kernel, serves every leaf cover and latency (each new record type costs ~30 s of numba)."""
    return np.dtype([
        ("q", "f8", (N,)), ("qd", "f8", (N,)), ("tau", "f8", (N,)),
        ("pos", "f8", (K, 3)), ("vel", "f8", (K, 3)), ("alive", "u1", (K,)),
        ("uv", "f8", (K, 4)), ("vis", "u1", (K,)), ("flow", "f8", (K, 4)), ("dist", "f8", (K, 2)),
        ("tip", "f8", (3,)), ("t", "i8"), ("spawned", "i8"), ("captures", "i8"), ("lost", "i8"),
        ("energy", "f8"), ("strike", "u1"), ("strike_caught", "u1"), ("phi", "f8"), ("first_capture_t", "i8"),
        ("left", "i8"), ("reward", "f8"), ("rew", REWARD),
        # each insect's value (1, or a large prey's: `envs.world.prey`), the episode's sums, and the stamina
        # spent (`HuntConfig.fatigue`)
        ("value", "f8", (K,)), ("value_caught", "f8"), ("value_spawned", "f8"), ("tired", "u1"),
        # the slots that hold floating debris (never alive: `envs.world.debris`) and the pieces the tongue took
        ("debris", "u1", (K,)), ("debris_taken", "i8"),
        ("stats", STATS_RECORD), ("physics", PHYSICS_RECORD),
        ("alarm", "f8", (K,)), ("flee", "f8", (K, 3)),  # evasion (`envs.world.insects.evade_one`)
        ("bond", "f8", (K,)),  # s each struck insect has been held (`capture_segment`'s stick_time; 0: none)
        ("wave", "f8", (N_WAVES, 4)),  # a wavy surface's waves this episode (`envs.world.surface.spawn_waves`)
        # its leaves, the first P.n_leaves slots (`envs.world.leaves.spawn_leaves`)
        ("leaf", "f8", (MAX_LEAVES, 2)), ("leaf_drift", "f8", (2,)),
        ("canopy", "f8", (MAX_CANOPY, 2)),  # its canopy overhead, the first P.n_canopy slots (`spawn_canopy`)
        ("current", "f8", (CURRENT_ROWS, 8)),  # its water current (`envs.world.current.spawn_current`)
        ("tau_water", "f8", (N,)),  # the last step's generalized force of the water's acceleration (a current)
        # the eyes' latency: the last lag + 1 frames' heads, insects and their liveness (frame t in slot t % (lag + 1))
        ("seen_head", "f8", (MAX_LAG_FRAMES + 1, 3)), ("seen_pos", "f8", (MAX_LAG_FRAMES + 1, K, 3)),
        ("seen_alive", "u1", (MAX_LAG_FRAMES + 1, K)),
        # the measurements observation's frames, newest first (`envs.hunt.layout.encode_measurement_frame`)
        ("meas", "f4", (frames, layout.meas_frame_size(K))),
    ])


def history_frames(cfg: HuntConfig) -> int:
    """Frames of history the state record holds: `MEAS_FRAMES` in measurements mode, 0 in the others."""
    return MEAS_FRAMES if cfg.obs_mode == "measurements" else 0


def pack(cfg: HuntConfig) -> tuple[np.ndarray, np.ndarray]:
    """(P, the (1,) `PARAMS` record array; body, the creature's (1,) `envs.creature.kernels.BODY` record)."""
    w, e, c = cfg.world, cfg.eye, cfg.creature
    P = np.zeros(1, dtype=PARAMS)
    derived = {
        "velocity_mode": cfg.action_mode == "velocity", "eye": eye_record(w, e)[0],
        "insect_height_lo": w.insect_height[0], "insect_height_hi": w.insect_height[1],
        "leave": w.boundary == "leave", "flight": flight_record(w, cfg.control_dt)[0],
        # erratic flight: 3 standard deviations of its velocity fit the scale
        "velocity_scale": max(w.top_speed, w.climb_speed, 3.0 * w.flight_sigma, 3.0 * w.flight_sigma_z, 0.05),
        "sparse": cfg.reward_mode == "sparse", "obs_mode": OBS_CODE[cfg.obs_mode], "water": c.has_water,
        "waves": w.waves, "wave_omega": wave_omega(w.wave_lengths), "n_leaves": w.n_leaves,
        "lag": cfg.lag_frames, "current": w.current, "current_mass": c.current_mass() if w.current else 0.0,
        "integrator": CK.ROSW if cfg.integrator == "rosw" else CK.RK4,
    }
    for name in PARAMS.names:
        if name in derived:
            P[name] = derived[name]
        else:
            P[name] = next(getattr(o, name) for o in (cfg, w, e) if hasattr(o, name))
    body = CK.body_record(c)
    return P, body


Limits = namedtuple("Limits", ["tau", "velocity", "lo", "hi"])
# one env's working copies of its state record's arrays (`_step_one`), or views of them (`observe`)
Env = namedtuple("Env", ["q", "qd", "pos", "vel", "alive", "tip", "debris"])
# the kernels' scratch, allocated once per batch call (`_scratch`): the step's (D, h, q_old, force: computed
# torque; lost, caught: the insects), the tip path's (qa, T, tip_a, tip_b, tip_m, tip_e), the eyes' (pos_buf,
# head, eyes), the observation's (uv_old, vis_old, front, key, order, point; eye_uv, eye_vis: each eye's own
# detections, measurements mode), the surface now (surf: wavy; flat: (0, 4)), the leaves now (leaves,
# (n_leaves, 2)), the frame the eyes see (seen_head, seen_pos, seen_alive: their latency), the integrator's
# `work`, a current's (flow_accel, tau_phys) and the debris' (taken: the pieces the tongue took; shown: the
# slots the eyes see, live insects and debris)
Scratch = namedtuple("Scratch", ["D", "h", "tau", "q_old", "force", "jac", "lost", "caught", "qa", "T", "tip_a",
                                 "tip_b", "tip_m", "tip_e", "pos_buf", "head", "eyes", "uv_old", "vis_old", "front",
                                 "key", "order", "point", "eye_uv", "eye_vis", "surf", "flat", "leaves", "seen_head",
                                 "seen_pos", "seen_alive", "work", "flow_accel", "tau_phys", "taken", "shown"])


@numba.njit(cache=True)
def _limits(P, body):
    """Contiguous copies of the records' limit arrays (actuators from P, joints from the body)."""
    return Limits(P.tau_limit.copy(), P.velocity_limit.copy(), body.q_lower.copy(), body.q_upper.copy())


@numba.njit(cache=True)
def _scratch(K, n_leaves):
    """A fresh `Scratch` for K insect slots and n_leaves leaves."""
    return Scratch(np.empty((N, N)), np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty((CK.NM, 3, N)),
                   np.empty(K, dtype=np.bool_), np.empty(K, dtype=np.bool_), np.empty(N), np.empty((4, 4)),
                   np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty((CK.NM, 3)), np.empty(3),
                   np.empty((2, 3)), np.empty((K, 4)), np.empty(K, dtype=np.uint8), np.empty(K, dtype=np.bool_),
                   np.empty(K), np.empty(K, dtype=np.int64), np.empty(3), np.empty((K, 4)),
                   np.empty((K, 2), dtype=np.uint8), np.empty((N_WAVES, 4)), np.empty((0, 4)),
                   np.empty((n_leaves, 2)), np.empty(3), np.empty((K, 3)), np.empty(K, dtype=np.uint8),
                   CK.make_work(), np.zeros(3), np.zeros(N), np.empty(K, dtype=np.bool_),
                   np.empty(K, dtype=np.uint8))


def obs_size(cfg: HuntConfig) -> int:
    return layout.obs_size(cfg.obs_mode, cfg.world.max_insects)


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


def seen_frame(t, lag):
    """The frame the eyes report at frame t, ``lag`` frames late (the reset's frame until then), and its slot
    in the latency ring (frame t is stored in slot t % (lag + 1)). Scalars in the kernels (`_seen_frame`),
    arrays for the pixels' renderer (`HuntBatch.observations`)."""
    seen = np.maximum(t - lag, 0)
    return seen, seen % (lag + 1)


_seen_frame = numba.njit(cache=True)(seen_frame)


@numba.njit(cache=True)
def _remember(s, head, pos, alive, lag, slot, scratch):
    """Store frame s.t (head, insects) in the latency ring and copy the frame the eyes see now (the ring's
    ``slot``, `seen_frame`) to scratch.seen_head, seen_pos, seen_alive. A reset fills every slot."""
    ring_head, ring_pos, ring_alive = s.seen_head, s.seen_pos, s.seen_alive
    n = lag + 1
    lo, hi = (0, n) if s.t == 0 else (s.t % n, s.t % n + 1)
    for j in range(lo, hi):
        ring_head[j] = head
        ring_pos[j] = pos
        ring_alive[j] = alive
    scratch.seen_head[:] = ring_head[slot]
    scratch.seen_pos[:] = ring_pos[slot]
    scratch.seen_alive[:] = ring_alive[slot]


@numba.njit(cache=True)
def _measure(eyes, pos, alive, noise, cam, scene, s, mode, scratch):
    """The eyes' measurement of the `Scene` into s.uv, vis, dist (and, measurements mode, each eye's own
    detections)."""
    out = Sight(s.uv, s.vis, s.dist, scratch.front)
    if mode == OBS_MEASUREMENTS:
        measure_eyes_one(eyes, pos, alive, noise, cam, scene, out, EyeSight(scratch.eye_uv, scratch.eye_vis))
    else:
        measure_one(eyes, pos, alive, noise, cam, scene, out)


@numba.njit(cache=True, inline="always")
def _look(s, env, P, body, noise, scratch):
    """The eyes at the env's pose (or at the pose `HuntConfig.lag_frames` ago, with that frame's insects): their
    measurement into the record ``s`` (uv, vis, dist; `_measure`) and the image flow since the last frame (a
    fresh episode's is zero). The eyes' positions are left in scratch.eyes."""
    q, pos, alive = env.q, env.pos, env.alive
    uv, vis, flow = s.uv, s.vis, s.flow
    shown = scratch.shown  # what the eyes can see: the live insects and the floating debris alike
    debris = env.debris
    for k in range(alive.shape[0]):
        shown[k] = alive[k] | debris[k]
    uv_old, vis_old = scratch.uv_old, scratch.vis_old
    cam = P.eye
    # the eyes: `envs.world.reach.head_one`, then `envs.world.optics.place_eyes`
    eyes = scratch.eyes
    head_one(q, body, scratch.pos_buf, scratch.head)
    seen_t, slot = _seen_frame(s.t, P.lag)  # the frame the eyes report: lag frames ago
    # (two branches, here and at the measurement: the ring's copies and the env's arrays are different types)
    if P.lag > 0:
        _remember(s, scratch.head, pos, shown, P.lag, slot, scratch)
        place_eyes(scratch.seen_head, cam.baseline, cam.eye_height, eyes)
    else:
        place_eyes(scratch.head, cam.baseline, cam.eye_height, eyes)
    uv_old[:] = uv
    vis_old[:] = vis
    surf = scratch.flat
    if P.waves:  # the surface at the seen frame's time
        surf = scratch.surf
        surface_now(s.wave, P.wave_omega, seen_t * P.control_dt, surf)
    leaves = scratch.leaves  # (0, 2) without leaves
    if leaves.shape[0] > 0:
        leaves_now(s.leaf, s.leaf_drift, seen_t * P.control_dt, leaves)
    scene = Scene(surf, leaves, s.canopy[:P.n_canopy])  # canopy (0, 2) under an open sky
    mode = P.obs_mode
    if P.lag > 0:
        _measure(eyes, scratch.seen_pos, scratch.seen_alive, noise, cam, scene, s, mode, scratch)
    else:
        _measure(eyes, pos, shown, noise, cam, scene, s, mode, scratch)
    if s.t > 0:
        flow_one(uv_old, vis_old, uv, vis, 1.0 / P.control_dt, flow)
    else:  # a fresh episode has no previous frame
        flow[:] = 0.0


@numba.njit(cache=True, inline="always")
def _write_measurements(s, q, qd, lim, cam, obs, scratch):
    """The measurements observation: this frame's detections, each eye's in image order, after the frames before
    it (zeros at reset), then the proprioception."""
    history = s.meas
    if s.t > 0:
        for h in range(history.shape[0] - 1, 0, -1):
            history[h, :] = history[h - 1, :]
    else:
        history[:, :] = 0.0
    layout.encode_measurement_frame(history[0], scratch.eye_uv, scratch.eye_vis, cam.centre, scratch.order)
    layout.encode_measurements(obs, 0, history)
    layout.encode_proprio(obs, history.size, q, qd, s.strike, s.strike_caught, lim)


@numba.njit(cache=True, inline="always")
def _nearest_first(uv, vis, pos, alive, eyes, cam, mode, scratch):
    """scratch.order: the insect slots nearest first, by stereo range (constant-corrected) for features, true
    range for state; a slot the eyes do not see (or, for state, a dead insect) last."""
    key, order, point = scratch.key, scratch.order, scratch.point
    K = alive.shape[0]
    for k in range(K):
        order[k] = k
        key[k] = np.inf
        if mode == OBS_STATE:
            if alive[k]:
                key[k] = math.sqrt((pos[k, 0] - eyes[0, 0]) ** 2 + (pos[k, 1] - eyes[0, 1]) ** 2
                                   + (pos[k, 2] - eyes[0, 2]) ** 2)
        elif vis[k] and stereo_point(uv[k], eyes[0], cam, True, point):
            key[k] = math.sqrt((point[0] - eyes[0, 0]) ** 2 + (point[1] - eyes[0, 1]) ** 2
                               + (point[2] - eyes[0, 2]) ** 2)
    for i in range(1, K):  # insertion sort, K <= 8 or so
        j = i
        while j > 0 and key[order[j]] < key[order[j - 1]]:
            order[j], order[j - 1] = order[j - 1], order[j]
            j -= 1


@numba.njit(cache=True, inline="always")
def _write_slots(obs, uv, flow, vis, pos, vel, alive, order, P, mode) -> int:
    """The insect slots of the features or state observation in ``order``; returns the next column."""
    col = 0
    K = alive.shape[0]
    if mode == OBS_FEATURES:
        fs = 1.0 / P.eye.resolution  # flow of one image width per second -> 1
        for i in range(K):
            k = order[i]
            layout.encode_features_slot(obs, col, uv[k], flow[k], vis[k], P.eye.centre, fs)
            col += SLOT_FEATURES
    elif mode == OBS_STATE:
        for i in range(K):
            k = order[i]
            layout.encode_state_slot(obs, col, pos[k], vel[k], alive[k], P)
            col += SLOT_STATE
    return col


@numba.njit(cache=True)
def _observe(s, env, P, lim, body, noise, obs, scratch):
    """Measure through the eyes at the env's pose (`_look`), then write the observation row: measurements, or
    the insect slots nearest first (features / state), then the proprioception.

    env: the env's current values (`Env`); the measurement lands in the record ``s`` (uv, vis, flow, dist).
    Record fields are taken once: numba rebuilds a nested array's view on every record access.
    """
    _look(s, env, P, body, noise, scratch)
    q, qd = env.q, env.qd
    mode = P.obs_mode
    if mode == OBS_MEASUREMENTS:
        _write_measurements(s, q, qd, lim, P.eye, obs, scratch)
        return
    uv, vis = s.uv, s.vis
    _nearest_first(uv, vis, env.pos, env.alive, scratch.eyes, P.eye, mode, scratch)
    col = _write_slots(obs, uv, s.flow, vis, env.pos, env.vel, env.alive, scratch.order, P, mode)
    layout.encode_proprio(obs, col, q, qd, s.strike, s.strike_caught, lim)


@numba.njit(cache=True)
def observe(S, noise, P, body, obs):
    """Observation of freshly reset envs (t = 0: no flow, no frames of history yet); also sets the tip,
    potential and count."""
    rec = body[0]
    prm = P[0]
    lim = _limits(prm, rec)
    scratch = _scratch(S[0].alive.shape[0], prm.n_leaves)
    T = scratch.T
    for b in range(S.shape[0]):
        s = S[b]
        env = Env(s.q, s.qd, s.pos, s.vel, s.alive, s.tip, s.debris)
        gen.fk(env.q, rec, T)
        env.tip[:] = T[:3, 3]
        s.phi = _potential(env.pos, env.alive, env.tip)
        s.left = np.sum(env.alive)
        _write_stats(s)
        _observe(s, env, prm, lim, rec, noise[b], obs[b], scratch)


@numba.njit(cache=True)
def _computed_torque(q, qd, action, P, lim, body, tau, scratch):
    """tau = D(q) K_v (qd* - qd) + C qd + g - Q_water, clipped to the actuator limits (velocity mode).

    The creature knows its own body in water: buoyancy, and the drag that matters for its light tongue.
    """
    D, h, force = scratch.D, scratch.h, scratch.force
    vlim, tlim, kv = lim.velocity, lim.tau, P.velocity_gain
    CK.inertia(q, body, D)
    gen.bias(q, qd, body, h)
    if P.water:
        CK.water_force(q, qd, body, scratch.jac, scratch.pos_buf, force)
        for i in range(N):
            h[i] -= force[i]
    for i in range(N):
        acc = 0.0
        for j in range(N):
            target = min(max(action[j], -1.0), 1.0) * vlim[j]
            acc += D[i, j] * kv * (target - qd[j])
        tau[i] = min(max(acc + h[i], -tlim[i]), tlim[i])


@numba.njit(cache=True)
def _tip_at(q, h, frac, body, work, scratch, out):
    """Tip position out (3,) at fraction ``frac`` of the integrator step of h that just ended at q, from
    its Hermite dense output (work.q0, work.v0 at the start, work.v_end at the end)."""
    qa, T, q0, v0, v1 = scratch.qa, scratch.T, work.q0, work.v0, work.v_end
    for i in range(N):
        qa[i] = CK.hermite(q0[i], v0[i], q[i], v1[i], h, frac)
    gen.fk(qa, body, T)
    for i in range(3):
        out[i] = T[i, 3]


@numba.njit(cache=True)
def _hunt_physics(env, tau, t_start, duration, P, body, scratch, bond):
    """Integrate the env's (q, qd) for ``duration`` s from t_start (s into the control period) with tau held,
    in integrator steps (RK4: of at most control_dt / physics_substeps; ROSW: error-controlled, the first
    from work.meta[2], the size the env's last interval found for its first), and catch along the way: every
    step's tip path (its Hermite dense output, in straight pieces of at most PATH_PIECE) is checked against
    the insects flying at pos + vel t; the caught ones are marked in scratch.caught (and the floating debris
    it touches, taken, in scratch.taken; ``bond``, the state's, holds the insects struck and not yet caught
    with a `stick_time`). Returns (status, captures, debris taken)."""
    q, qd, pos, vel, alive, debris = env.q, env.qd, env.pos, env.vel, env.alive, env.debris
    work, caught, spat, T = scratch.work, scratch.caught, scratch.taken, scratch.T
    lures = P.n_debris > 0
    tip_a, tip_b, tip_m, tip_e = scratch.tip_a, scratch.tip_b, scratch.tip_m, scratch.tip_e
    h = P.control_dt / P.physics_substeps
    method = P.integrator
    work.meta[0] = 0.0
    work.meta[1] = work.meta[2]  # ROSW: the first step the last interval's start found
    water = P.water
    grip = Adhesion(P.capture_radius, P.stick_speed, P.stick_time)
    t = 0.0
    n = 0
    n_taken = 0
    gen.fk(q, body, T)
    for i in range(3):
        tip_a[i] = T[i, 3]
    steps = 0
    while duration - t > 1e-9 * h:
        h_try = CK.fit_step(work.meta[1], duration - t) if method == CK.ROSW else min(h, duration - t)
        status, taken = CK.advance(q, qd, tau, body, water, True, h_try, work, method, P.integrator_tol)
        if status != CK.OK:
            return status, n, n_taken
        steps += 1
        method, h, stalled = CK.carry_on(steps, method, h, work.stats)  # a crawling ROSW interval: RK4 finishes it
        if stalled:
            return CK.STALLED, n, n_taken
        if t == 0.0:
            work.meta[2] = work.meta[1]  # what the controller makes of this interval's first step
        # the step's tip path: its length through the midpoint, then that many straight pieces
        _tip_at(q, taken, 0.5, body, work, scratch, tip_m)
        gen.fk(q, body, T)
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
                _tip_at(q, taken, j / pieces, body, work, scratch, tip_b)
            tb = t_start + t + taken * j / pieces
            n += capture_segment(pos, vel, alive, ta, tb, tip_a, tip_b, grip, bond, caught)
            if lures:  # the sticky tip takes floating debris too (for nothing)
                n_taken += capture_segment(pos, vel, debris, ta, tb, tip_a, tip_b, grip, bond, spat)
            ta = tb
            for i in range(3):
                tip_a[i] = tip_b[i]
        t += taken
    return CK.OK, n, n_taken


PATH_PIECE = 0.002  # m: longest straight piece of the tip path that capture checks


@numba.njit(cache=True)
def _current_push(s, q, dt, P, body, scratch):
    """A current at the control period's start (`envs.world.current.current_now`): the water's velocity into
    the integrator's work.flow (the drag's), and the Froude-Krylov and added-mass force of its acceleration,
    P.current_mass dU/dt at the body's centre, as the generalized force s.tau_water; both held over the
    period."""
    a = scratch.flow_accel
    current_now(s.current, s.t * dt, scratch.work.flow, a)
    jac = scratch.jac
    gen.mass_jacobians(q, body, jac)
    m = P.current_mass
    push = s.tau_water
    for i in range(N):
        push[i] = m * (jac[0, 0, i] * a[0] + jac[0, 1, i] * a[1] + jac[0, 2, i] * a[2])


@numba.njit(cache=True, inline="always")
def _drive(s, env, action, P, lim, body, scratch):
    """The control period's physics: the action as generalized force within the actuator limits (torque
    mode, or velocity mode's computed-torque loop), a current's push added, then `_hunt_physics`, the sticky
    tip catching along its integrated path while the insects fly straight (they turn only at the step's end).
    Counts the integrator's work in s.physics and the actuators' in s.energy. Returns (status, insects caught,
    debris taken, the period's actuator work in J)."""
    tau, q_old = scratch.tau, scratch.q_old
    q, qd = env.q, env.qd
    dt = P.control_dt
    q0 = q.copy()
    work, phys = scratch.work, s.physics
    work.meta[2] = phys.h_start if phys.h_start > 0.0 else P.control_dt / P.physics_substeps
    for i in range(4):
        work.stats[i] = 0.0
    e_step = 0.0
    n_caught = 0
    n_taken = 0
    tau_phys = tau  # what the physics gets: the actuators' tau, plus a current's push
    if P.current:  # the water's velocity and push, held over the control period (still water: work.flow stays 0)
        tau_phys = scratch.tau_phys
        _current_push(s, q, dt, P, body, scratch)
    if P.velocity_mode:
        # velocity mode: the computed-torque loop runs at its own rate, tau recomputed every 1/n_loop of
        # the step (a 50 Hz zero-order hold is too slow for the featherweight tongue joints)
        n_loop = P.velocity_substeps
        for j in range(n_loop):
            _computed_torque(q, qd, action, P, lim, body, tau, scratch)
            if P.current:
                for i in range(N):
                    tau_phys[i] = tau[i] + s.tau_water[i]
            q_old[:] = q
            status, got, took = _hunt_physics(env, tau_phys, j * dt / n_loop, dt / n_loop, P, body, scratch, s.bond)
            if status != CK.OK:
                return status, n_caught, n_taken, e_step
            n_caught += got
            n_taken += took
            for i in range(N):
                e_step += abs(tau[i] * (q[i] - q_old[i]))
    else:
        tlim = lim.tau
        for i in range(N):
            tau[i] = min(max(action[i], -1.0), 1.0) * tlim[i]
            if P.current:
                tau_phys[i] = tau[i] + s.tau_water[i]
        status, n_caught, n_taken = _hunt_physics(env, tau_phys, 0.0, dt, P, body, scratch, s.bond)
        if status != CK.OK:
            return status, n_caught, n_taken, e_step
        for i in range(N):
            e_step += abs(tau[i] * (q[i] - q0[i]))
    phys.h_start = work.meta[2]
    phys.steps += work.stats[0]
    phys.evaluations += work.stats[1]
    phys.rejected += work.stats[2]
    phys.fallbacks += work.stats[3]
    s.tau[:] = tau
    s.energy += e_step
    return CK.OK, n_caught, n_taken, e_step


@numba.njit(cache=True, inline="always")
def _world_moves(s, env, noise, P, n_taken, scratch):
    """After the physics: the insects left fly on (erratic flight: its standard normals follow the pixel
    noise's 4 columns), the ones that saw the tip loom flee (s.tip: still the step's start), the debris the
    tongue left drifts on."""
    pos, vel, alive, tip, debris = env.pos, env.vel, env.alive, env.tip, env.debris
    s.lost += move_one(Insects(pos, vel, alive, scratch.lost), noise[:, PIXEL_NOISE:], P.flight)
    if P.flight.evasive:
        evade_one(pos, vel, alive, s.alarm, s.flee, s.tip, tip, noise[:, PIXEL_NOISE:], P.flight)
    if P.n_debris > 0:
        drift_debris(pos, vel, debris, P.arena_half_width, P.control_dt, s.vis)
        s.debris_taken += n_taken


@numba.njit(cache=True, inline="always")
def _tally(s, env, P, n_caught, e_step, scratch):
    """The step's captures and their value, stamina, insects left and strikes (the tongue going out past the
    threshold and back; a strike that caught nothing is a miss), then its reward terms: one line per term of
    the state's REWARD record, weighted by its P.w_<term> (a new term: its HuntConfig field w_<term>, its line
    here; REWARD, PARAMS, the sum and the info keys follow)."""
    q, pos, alive, tip = env.q, env.pos, env.alive, env.tip
    caught = scratch.caught
    K = alive.shape[0]
    if n_caught > 0 and s.captures == 0:
        s.first_capture_t = s.t + 1
    s.captures += n_caught
    v_caught = 0.0  # the caught insects' value (all 1 without prey kinds: exactly n_caught)
    if n_caught > 0:
        value = s.value
        for k in range(K):
            if caught[k]:
                v_caught += value[k]
    s.value_caught += v_caught
    if P.fatigue > 0.0 and s.energy * P.fatigue >= 1.0:  # stamina spent: the episode ends
        s.tired = 1
    left = 0
    for k in range(K):
        left += alive[k]
    s.left = left
    miss = False
    out = q[6] > P.strike_threshold
    if out and not s.strike:
        s.strike = 1
        s.strike_caught = 0
    if s.strike and n_caught > 0:
        s.strike_caught = 1
    if s.strike and not out:
        miss = not s.strike_caught
        s.strike = 0
    s.t += 1
    rew = s.rew
    phi_new = _potential(pos, alive, tip)
    rew.reward_capture = P.w_capture * v_caught
    rew.reward_approach = P.w_approach * (P.gamma * phi_new - s.phi)
    rew.reward_energy = -P.w_energy * e_step
    rew.reward_miss = -P.w_miss if miss else 0.0
    s.reward = _total_reward(rew, P.sparse)
    s.phi = phi_new


@numba.njit(cache=True)
def _step_one(s, action, noise, P, lim, body, obs, scratch) -> int:
    """One env's control period (see `step`): the physics (`_drive`), the world's motion after it
    (`_world_moves`), the step's tally and reward (`_tally`), the observation (`_observe`). Returns a
    creature-kernel status."""
    caught, T = scratch.caught, scratch.T
    K = noise.shape[0]
    # work on contiguous copies: numba types record fields as any-layout arrays, which cost more in the
    # hot loops; they are written back at the end
    env = Env(s.q.copy(), s.qd.copy(), s.pos.copy(), s.vel.copy(), s.alive.copy(), s.tip.copy(), s.debris.copy())
    q, qd, pos, vel, alive, tip, debris = env
    for i in range(N):
        if not math.isfinite(action[i]):
            return CK.NONFINITE
    for k in range(K):
        caught[k] = False
        scratch.taken[k] = False
    status, n_caught, n_taken, e_step = _drive(s, env, action, P, lim, body, scratch)
    if status != CK.OK:
        return status
    gen.fk(q, body, T)
    for i in range(3):
        tip[i] = T[i, 3]
    _world_moves(s, env, noise, P, n_taken, scratch)
    _tally(s, env, P, n_caught, e_step, scratch)
    _observe(s, env, P, lim, body, noise, obs, scratch)
    s.q[:], s.qd[:], s.pos[:], s.vel[:], s.alive[:], s.tip[:], s.debris[:] = q, qd, pos, vel, alive, tip, debris
    _write_stats(s)
    return CK.OK


@numba.njit(cache=True)
def _step_range(S, action, noise, P, body, obs, status, active):
    """Step the envs of S (a batch or a chunk of one) where ``active``; status[b] gets each env's code (OK for
    an env not stepped). Returns the first failing env, or -1."""
    rec = body[0]
    prm = P[0]
    lim = _limits(prm, rec)
    scratch = _scratch(noise.shape[1], prm.n_leaves)
    first = -1
    for b in range(S.shape[0]):
        if not active[b]:
            status[b] = CK.OK
            continue
        status[b] = _step_one(S[b], action[b], noise[b], prm, lim, rec, obs[b], scratch)
        if status[b] != CK.OK and first < 0:
            first = b
    return first


@numba.njit(cache=True, parallel=True)
def _step_parallel(S, action, noise, P, body, obs, status, active, n_chunks):
    """`_step_range` on n_chunks chunks, each with its own scratch. Returns the first failing env, or -1."""
    B = S.shape[0]
    for c in numba.prange(n_chunks):
        lo, hi = c * B // n_chunks, (c + 1) * B // n_chunks
        _step_range(S[lo:hi], action[lo:hi], noise[lo:hi], P, body, obs[lo:hi], status[lo:hi], active[lo:hi])
    for b in range(B):
        if status[b] != CK.OK:
            return b
    return -1


def step(S: np.ndarray, action: np.ndarray, noise: np.ndarray, P: np.ndarray, body: np.ndarray,
         obs: np.ndarray, status: np.ndarray, active: np.ndarray) -> tuple[int, int]:
    """Advance the envs where ``active`` by one control period, in place (the others are left as they are:
    their action and noise rows are not read). Returns (status, env index) like the creature kernels.

    S (B,) state records, action (B, N_DOF) in [-1, 1] (clipped; NaN/inf -> NONFINITE), noise (B, K, 4) px
    (B, K, 7 with erratic flight: then its last 3 columns are the flight's standard normals, `FLIGHT_NOISE`;
    B, K, 9 with evasion, `EVASIVE_WIDTH`: then 2 more for the escape direction),
    P the (1,) `PARAMS` record array, body the creature's (1,) `envs.creature.kernels.BODY` record array, obs
    (B, obs_size) out, status (B,) int64 scratch, active (B,) bool; each env's reward terms go to its ``rew``
    record, their sum to its ``reward`` field. Large batches run in parallel chunks (each with its own scratch
    buffers); small ones serially, where threads would cost more. A mask, not a copy of the active envs'
    records: a batch of 1024 holds 8 MB of them, copied out and back on every step some env sat out.
    """
    B = S.shape[0]
    if B >= PARALLEL_MIN_BATCH:
        first = _step_parallel(S, action, noise, P, body, obs, status, active, min(B, 4 * numba.get_num_threads()))
    else:
        first = _step_range(S, action, noise, P, body, obs, status, active)
    return (CK.OK, -1) if first < 0 else (int(status[first]), int(first))


PARALLEL_MIN_BATCH = 64

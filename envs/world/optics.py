"""Eyes, refraction at the water surface, projection and stereo triangulation.

Refraction (exact): the ray from an insect P in air to an eye E under water crosses the surface z = 0 at
S, in the vertical plane through E and P, with sin(theta_air) = n sin(theta_water) (Snell). With rho the
horizontal distance E-P, h_w = -E_z, h_a = P_z and r the horizontal distance E-S, r solves

    f(r) = (rho - r) / sqrt((rho - r)^2 + h_a^2) - n r / sqrt(r^2 + h_w^2) = 0,   0 <= r <= rho,

f strictly decreasing; `surface_crossing` solves it by Newton's method to machine precision. The eye sees the
insect along S - E: always inside Snell's window, the cone of half-angle asin(1/n) = 48.6 deg around the
vertical through which all of the world above the water appears.

Constant correction (assumption 7): in the paraxial limit the apparent point lies straight above the real
one at n times its height, whatever the eye's depth. So triangulating the apparent rays and dividing the
height above the surface by n undoes refraction with one constant; `refraction_correction_error` measures
what that costs away from the axis.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from envs.creature.params import CreatureParams

from .canopy import against_canopy
from .leaves import under_leaf
from .params import EyeParams, WorldParams
from .surface import N_WAVES, tilt_ray

FLAT = np.zeros((0, 4))  # the flat surface as a "surface now" (`envs.world.surface`)
BARE = np.zeros((0, 2))  # no leaves as "leaves now" (`envs.world.leaves`)

# What the eyes look through and past, one record for the kernels: the water surface now (N, 4;
# `envs.world.surface`, (0, 4) flat), the floating leaves now (n, 2; `envs.world.leaves`, (0, 2) none) and
# the foliage overhead (m, 2; `envs.world.canopy`, (0, 2) an open sky)
Scene = namedtuple("Scene", ["surface", "leaves", "canopy"])


def snell_window_half_angle(n: float) -> float:
    """Half-angle (rad) of the cone under water through which the whole sky is seen."""
    return math.asin(1.0 / n)


# The eyes as the kernels read them: one record built from (WorldParams, EyeParams) by `eye_record`
EYE_RECORD = np.dtype([
    ("n_water", "f8"), ("refraction", "?"), ("leaf_radius", "f8"),  # the world's water surface
    ("focal_px", "f8"), ("centre", "f8"), ("resolution", "f8"),  # px: f, the image centre, the image width
    ("baseline", "f8"), ("eye_height", "f8"), ("quantize", "?"),
    ("sight_range", "f8"),  # m: the farthest apparent distance an eye detects an insect at (0: any)
    ("canopy_radius", "f8"), ("canopy_height", "f8"),  # m: the foliage overhead (`envs.world.canopy`)
])


def eye_record(world: WorldParams, eye: EyeParams) -> np.ndarray:
    """The (1,) `EYE_RECORD` array of these eyes in this world."""
    r = np.zeros(1, dtype=EYE_RECORD)
    r["n_water"], r["refraction"], r["leaf_radius"] = world.n_water, world.refraction, world.leaf_radius
    r["focal_px"], r["centre"], r["resolution"] = eye.focal_px(), 0.5 * eye.resolution, eye.resolution
    r["baseline"], r["eye_height"], r["quantize"] = eye.baseline, eye.eye_height, eye.quantize
    r["sight_range"] = eye.sight_range(world.insect_radius)
    r["canopy_radius"], r["canopy_height"] = world.canopy_radius, world.canopy_height
    return r


@numba.njit(cache=True)
def place_eyes(head, baseline, eye_height, out):
    """The eyes' geometry, for the env kernel and `eye_positions` alike: (left, right) eye positions
    out (2, 3) for a head position (3,), -+baseline/2 along world y and eye_height up."""
    for e in range(2):
        out[e, 0] = head[0]
        out[e, 1] = head[1] + (e - 0.5) * baseline
        out[e, 2] = head[2] + eye_height


@numba.njit(cache=True)
def _place_eyes_batch(heads, baseline, eye_height, out):
    for b in range(heads.shape[0]):
        place_eyes(heads[b], baseline, eye_height, out[b])


def eye_positions(head: np.ndarray, eye: EyeParams) -> np.ndarray:
    """World positions (..., 2, 3) of the (left, right) eyes for head positions (..., 3).

    ``head`` is the origin of DH frame 4 (the first tongue joint): body centre + (0, 0, a4), see
    `envs.world.reach.head_position`.
    """
    head = np.asarray(head, dtype=float)
    if head.ndim == 0 or head.shape[-1] != 3:
        raise ValueError(f"head must have shape (..., 3), got {head.shape}")
    heads = np.ascontiguousarray(head.reshape(-1, 3))
    out = np.empty((len(heads), 2, 3))
    _place_eyes_batch(heads, float(eye.baseline), float(eye.eye_height), out)
    return out.reshape(*head.shape[:-1], 2, 3)


@numba.njit(cache=True)
def surface_crossing(ex, ey, ez, px, py, pz, n):
    """Horizontal distance r from the eye to where the refracted ray crosses z = 0, and rho.

    Solved for s = sin(theta_water): g(s) = h_w s / sqrt(1 - s^2) + h_a n s / sqrt(1 - n^2 s^2) - rho = 0
    is increasing and convex on [0, 1/n), so Newton started at an upper bound of the root converges
    monotonically from the right (4 iterations typically, 10 at most in tests).
    """
    dx = px - ex
    dy = py - ey
    rho = math.sqrt(dx * dx + dy * dy)
    hw = -ez
    ha = pz
    if rho == 0.0:
        return 0.0, 0.0
    # the root lies below both: the straight eye->point ray in water, and the straight ray in air
    s = min(rho / math.sqrt(rho * rho + hw * hw), rho / (n * math.sqrt(rho * rho + ha * ha)))
    for _ in range(60):
        c2 = 1.0 - s * s
        m2 = 1.0 - n * n * s * s
        g = hw * s / math.sqrt(c2) + ha * n * s / math.sqrt(m2) - rho
        gp = hw / (c2 * math.sqrt(c2)) + ha * n / (m2 * math.sqrt(m2))
        ds = g / gp
        s -= ds
        if ds <= 1e-13 * s:  # quadratic convergence: the error is now ~1e-26, far below rounding
            break
    return hw * s / math.sqrt(1.0 - s * s), rho


@numba.njit(cache=True)
def apparent_ray(ex, ey, ez, px, py, pz, n, refract, surf, out):
    """Unit direction from the eye to where it sees P (out[0:3]), where that ray crosses z = 0 (out[3:5]; NaN
    if it does not) and the apparent distance (returned).

    Refraction applies when the eye is under water and P above it; the apparent distance (for the blob
    size) is the paraxial one: water path + n x air path. ``surf`` is the surface now ((0, 4): flat; else a
    wavy one, `envs.world.surface`: the ray refracts at its local normal, and points hidden behind a wave
    come back with out[2] = -1).
    """
    if refract and ez < 0.0 and pz > 0.0:
        r, rho = surface_crossing(ex, ey, ez, px, py, pz, n)
        if rho > 0.0:
            sx = ex + (px - ex) * (r / rho)
            sy = ey + (py - ey) * (r / rho)
        else:
            sx = ex
            sy = ey
        wx, wy, wz = sx - ex, sy - ey, -ez
        lw = math.sqrt(wx * wx + wy * wy + wz * wz)
        out[3], out[4] = sx, sy
        ax, ay = px - sx, py - sy
        la = math.sqrt(ax * ax + ay * ay + pz * pz)
        if surf.shape[0] == 0:
            out[0], out[1], out[2] = wx / lw, wy / lw, wz / lw
        elif not tilt_ray(surf, sx, sy, ax / la, ay / la, pz / la, n, out):
            out[0], out[1], out[2] = 0.0, 0.0, -1.0
        return lw + n * la
    dx, dy, dz = px - ex, py - ey, pz - ez
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    out[0], out[1], out[2] = dx / d, dy / d, dz / d
    out[3] = out[4] = math.nan
    if ez < 0.0 < pz or pz < 0.0 < ez:  # a straight ray (no refraction) through the surface
        t = -ez / dz
        out[3], out[4] = ex + t * dx, ey + t * dy
    return d


@numba.njit(cache=True)
def project_one(eyes, pts, alive, cam, scene, uv, dist, front):
    """One env: pixels (uL, vL, uR, vR) of its K insects. eyes (2, 3), pts (K, 3), alive (K,), cam an
    `EYE_RECORD`, scene a `Scene` (the surface, the leaves and the foliage now).

    Writes uv (K, 4) px, dist (K, 2) apparent distances (m) and front (K,) (in front of both eyes, and
    hidden from neither by a leaf; an eye's pixel is 0 where it does not see the insect).
    Camera axes: x_c = world +y, y_c = world -x, z_c = world +z; u = c + f x_c / z_c.
    """
    d = np.empty(5)
    for k in range(pts.shape[0]):
        front[k] = False
        if not alive[k]:
            for j in range(4):
                uv[k, j] = 0.0
            dist[k, 0] = 0.0
            dist[k, 1] = 0.0
            continue
        ok = True
        for e in range(2):
            ok = project_eye(eyes, e, pts, k, cam, scene, uv, dist, d) and ok
        front[k] = ok


@numba.njit(cache=True)
def project_eye(eyes, e, pts, k, cam, scene, uv, dist, d):
    """Eye e alone (0 left, 1 right) on insect k: its pixel (uv[k, 2e], uv[k, 2e + 1]) and apparent distance
    dist[k, e], as `project_one` writes them, through the `Scene`'s surface now past its leaves now, against
    the sky or its canopy; d (5,) scratch. Returns whether k is in front of eye e, within its sight, no leaf
    hides it and no foliage is behind it (its pixel is 0 otherwise)."""
    n, refract, f, c = cam.n_water, cam.refraction, cam.focal_px, cam.centre
    leaves, canopy = scene.leaves, scene.canopy
    dist[k, e] = apparent_ray(eyes[e, 0], eyes[e, 1], eyes[e, 2], pts[k, 0], pts[k, 1], pts[k, 2], n, refract,
                              scene.surface, d)
    far = cam.sight_range > 0.0 and dist[k, e] > cam.sight_range
    if d[2] > 1e-9 and not far and not (leaves.shape[0] > 0 and under_leaf(leaves, cam.leaf_radius, d[3], d[4])) \
            and not (canopy.shape[0] > 0 and against_canopy(canopy, cam.canopy_radius, cam.canopy_height, pts[k, 0],
                                                            pts[k, 1], pts[k, 2], d[3], d[4])):
        uv[k, 2 * e] = c + f * d[1] / d[2]
        uv[k, 2 * e + 1] = c - f * d[0] / d[2]
        return True
    uv[k, 2 * e] = 0.0
    uv[k, 2 * e + 1] = 0.0
    return False


@numba.njit(cache=True, parallel=True)
def stereo_project(eyes, pts, alive, cams, scene, uv, dist, front):
    """`project_one` over a batch: eyes (B, 2, 3), pts (B, K, 3), alive (B, K), cams the (1,) `EYE_RECORD`,
    scene a `Scene` of each env's surface now (B, N, 4), leaves now (B, n, 2) and foliage (B, m, 2)."""
    surf, leaves, canopy = scene
    for b in numba.prange(pts.shape[0]):  # cams[0] inside: a record captured by a parallel loop fails to lower
        project_one(eyes[b], pts[b], alive[b], cams[0], Scene(surf[b], leaves[b], canopy[b]), uv[b], dist[b],
                    front[b])


def surface_batch(surface: np.ndarray | None, B: int) -> np.ndarray:
    """A batch's surface now, (B, N, 4) float64: ``surface`` checked, or the flat one (B, 0, 4) for None."""
    if surface is None:
        return np.zeros((B, 0, 4))
    surface = np.ascontiguousarray(surface, dtype=np.float64)
    if surface.shape != (B, N_WAVES, 4):
        raise ValueError(f"surface must have shape ({B}, {N_WAVES}, 4) (`envs.world.surface.surface_at`) or be "
                         f"None (flat), got {surface.shape}")
    return surface


def leaves_batch(leaves: np.ndarray | None, B: int, name: str = "leaves") -> np.ndarray:
    """A batch's leaves now (or, ``name`` "canopy", its canopy), (B, n, 2) float64: checked, or none (B, 0, 2)
    for None."""
    if leaves is None:
        return np.zeros((B, 0, 2))
    leaves = np.ascontiguousarray(leaves, dtype=np.float64)
    if leaves.ndim != 3 or leaves.shape[0] != B or leaves.shape[2] != 2:
        source = "envs.world.leaves.leaves_at" if name == "leaves" else "envs.world.canopy.spawn_canopy"
        raise ValueError(f"{name} must have shape ({B}, n, 2) (`{source}`) or be None, got {leaves.shape}")
    return leaves


def project(eyes: np.ndarray, points: np.ndarray, alive: np.ndarray, world: WorldParams,
            eye: EyeParams, surface: np.ndarray | None = None,
            leaves: np.ndarray | None = None,
            canopy: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Noise-free (uv (B,K,4), apparent distance (B,K,2), in_front (B,K)) at the eyes' resolution, through
    the flat surface or each env's ``surface`` now (B, N_WAVES, 4), past each env's ``leaves`` now (B, n, 2:
    a hidden insect is not in front), against each env's ``canopy`` (B, m, 2; `envs.world.canopy`: an insect
    in front of foliage is not seen)."""
    eyes = np.ascontiguousarray(eyes, dtype=np.float64)
    points = np.ascontiguousarray(points, dtype=np.float64)
    B, K = points.shape[:2]
    if eyes.shape != (B, 2, 3) or points.shape != (B, K, 3):
        raise ValueError(f"eyes must be (B, 2, 3) and points (B, K, 3), got {eyes.shape} and {points.shape}")
    surf, lv, cn = surface_batch(surface, B), leaves_batch(leaves, B), leaves_batch(canopy, B, "canopy")
    uv = np.empty((B, K, 4))
    dist = np.empty((B, K, 2))
    front = np.empty((B, K), dtype=np.bool_)
    stereo_project(eyes, points, np.ascontiguousarray(alive, dtype=np.bool_), eye_record(world, eye),
                   Scene(surf, lv, cn), uv, dist, front)
    return uv, dist, front


@numba.njit(cache=True)
def _trace(E, P, n, S, sin_w, sin_a):
    for i in range(E.shape[0]):
        r, rho = surface_crossing(E[i, 0], E[i, 1], E[i, 2], P[i, 0], P[i, 1], P[i, 2], n)
        t = r / rho if rho > 0 else 0.0
        S[i, 0] = E[i, 0] + (P[i, 0] - E[i, 0]) * t
        S[i, 1] = E[i, 1] + (P[i, 1] - E[i, 1]) * t
        S[i, 2] = 0.0
        hw, ha = -E[i, 2], P[i, 2]
        sin_w[i] = r / math.sqrt(r * r + hw * hw)
        sin_a[i] = (rho - r) / math.sqrt((rho - r) ** 2 + ha * ha)


def trace_refraction(eyes: np.ndarray, points: np.ndarray, n: float) -> tuple[np.ndarray, ...]:
    """Surface crossing (..., 3), sin(theta_water) and sin(theta_air) of each eye-point ray."""
    E = np.asarray(eyes, dtype=float)
    P = np.asarray(points, dtype=float)
    E, P = np.broadcast_arrays(E, P)
    if E.shape[-1] != 3 or (E[..., 2] >= 0).any() or (P[..., 2] <= 0).any():
        raise ValueError("eyes must be under water (z < 0) and points above it (z > 0), shape (..., 3)")
    shape = E.shape[:-1]
    E2, P2 = np.ascontiguousarray(E.reshape(-1, 3)), np.ascontiguousarray(P.reshape(-1, 3))
    S = np.empty_like(E2)
    sw, sa = np.empty(len(E2)), np.empty(len(E2))
    _trace(E2, P2, float(n), S, sw, sa)
    return S.reshape(*shape, 3), sw.reshape(shape), sa.reshape(shape)


def pixel_rays(uv: np.ndarray, eye: EyeParams) -> np.ndarray:
    """World unit directions (..., 2, 3) of the (left, right) pixels in uv (..., 4)."""
    f, c = eye.focal_px(), 0.5 * eye.resolution
    xc = (uv[..., 0::2] - c) / f
    yc = (uv[..., 1::2] - c) / f
    d = np.stack([-yc, xc, np.ones_like(xc)], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def triangulate(uv: np.ndarray, eyes: np.ndarray, eye: EyeParams, correction: str | None = None,
                n_water: float = 1.333) -> tuple[np.ndarray, np.ndarray]:
    """World points (B, K, 3) from stereo pixels (B, K, 4), and valid (B, K).

    ``correction``: None triangulates the apparent rays as straight lines (rectified disparity, depth
    Z = f b / (uL - uR)); ``"constant"`` then divides the height above the surface by n (assumption 7's
    constant correction, exact in the paraxial limit); ``"exact"`` refracts both pixel rays where they meet
    the surface (the eyes' depth is known from proprioception) and intersects the rays in air. Invalid
    points (disparity <= 0, or a ray outside Snell's window) come back as zeros with valid False.
    """
    if correction not in (None, "constant", "exact"):
        raise ValueError(f"correction must be None, 'constant' or 'exact', got {correction!r}")
    uv = np.asarray(uv, dtype=float)
    eyes = np.asarray(eyes, dtype=float)
    f, c = eye.focal_px(), 0.5 * eye.resolution
    disparity = uv[..., 0] - uv[..., 2]
    valid = disparity > 1e-9
    if correction == "exact":
        pts, ok = _triangulate_refracted(uv, eyes, eye, n_water)
        valid &= ok
        return np.where(valid[..., None], pts, 0.0), valid
    pts = np.zeros(uv.shape[:-1] + (3,))
    valid = np.zeros(uv.shape[:-1], dtype=bool)
    cams = np.zeros(1, dtype=EYE_RECORD)
    cams["focal_px"], cams["centre"], cams["baseline"], cams["n_water"] = f, c, eye.baseline, n_water
    _triangulate_straight(uv, eyes, cams, correction == "constant", pts, valid)
    return pts, valid


@numba.njit(cache=True)
def stereo_point(uv, left_eye, cam, constant, out):
    """One stereo measurement (uL, vL, uR, vR) -> world point ``out`` (3,); False where disparity <= 0.

    Straight rays from the left eye (rectified disparity, depth Z = f b / (uL - uR)); ``constant`` divides
    a height above the surface by n (assumption 7). The fused env step and `triangulate` both use it; cam
    is an `EYE_RECORD` (focal_px, centre, baseline, n_water read).
    """
    f, c, baseline, n_water = cam.focal_px, cam.centre, cam.baseline, cam.n_water
    disparity = uv[0] - uv[2]
    if not disparity > 1e-9:
        out[0] = out[1] = out[2] = 0.0
        return False
    Z = f * baseline / disparity
    out[0] = left_eye[0] - (0.5 * (uv[1] + uv[3]) - c) * Z / f
    out[1] = left_eye[1] + (uv[0] - c) * Z / f
    out[2] = left_eye[2] + Z
    if constant and out[2] > 0.0:
        out[2] /= n_water
    return True


@numba.njit(cache=True)
def _triangulate_straight(uv, eyes, cams, constant, pts, valid):
    cam = cams[0]
    for b in range(uv.shape[0]):
        for k in range(uv.shape[1]):
            valid[b, k] = stereo_point(uv[b, k], eyes[b, 0], cam, constant, pts[b, k])


def _triangulate_refracted(uv: np.ndarray, eyes: np.ndarray, eye: EyeParams, n: float
                           ) -> tuple[np.ndarray, np.ndarray]:
    d = pixel_rays(uv, eye)  # (B, K, 2, 3) in water
    E = eyes[:, None, :, :]  # (B, 1, 2, 3)
    t = -E[..., 2] / np.maximum(d[..., 2], 1e-12)
    S = E + t[..., None] * d  # where each ray meets the surface
    cos_i = d[..., 2]
    sin2_t = n * n * (1.0 - cos_i * cos_i)
    ok = (sin2_t < 1.0).all(axis=-1) & (E[..., 2] < 0).all(axis=-1)
    cos_t = np.sqrt(np.clip(1.0 - sin2_t, 0.0, 1.0))
    air = n * d
    air[..., 2] += cos_t - n * cos_i  # Snell in vector form, normal +z, from water (n) into air (1)
    # midpoint of the common perpendicular of the rays S_L + s a_L and S_R + r a_R
    a, b = air[..., 0, :], air[..., 1, :]
    w0 = S[..., 0, :] - S[..., 1, :]
    aa, bb, ab = (a * a).sum(-1), (b * b).sum(-1), (a * b).sum(-1)
    aw, bw = (a * w0).sum(-1), (b * w0).sum(-1)
    den = aa * bb - ab * ab
    ok &= den > 1e-15
    den = np.where(ok, den, 1.0)
    s = (ab * bw - bb * aw) / den
    r = (aa * bw - ab * aw) / den
    pts = 0.5 * (S[..., 0, :] + s[..., None] * a + S[..., 1, :] + r[..., None] * b)
    return pts, ok


def stereo_depth(uv: np.ndarray, eye: EyeParams, min_disparity: float = 1e-9) -> np.ndarray:
    """Depth Z = f b / (uL - uR) (m, along the optical axis, apparent: before any refraction correction) of
    stereo pixels (..., 4), the disparity clamped below at ``min_disparity`` px (`stereo_point`'s formula)."""
    uv = np.asarray(uv, dtype=float)
    return eye.focal_px() * eye.baseline / np.maximum(uv[..., 0] - uv[..., 2], min_disparity)


def stereo_depth_sigma(depth: np.ndarray, eye: EyeParams, pixel_sigma: float) -> np.ndarray:
    """First-order std of stereo depth Z: Z^2 sigma_disparity / (f b), sigma_disparity = sqrt(2) sigma."""
    return np.asarray(depth) ** 2 * math.sqrt(2.0) * pixel_sigma / (eye.focal_px() * eye.baseline)


def stereo_point_sigma(depth: np.ndarray, eye: EyeParams, pixel_sigma: float, n_water: float) -> np.ndarray:
    """First-order std (..., 3) of a `stereo_point` with the constant correction at apparent depth Z (...):
    Z sigma / f across the axis (x, y), `stereo_depth_sigma` / n along it (z)."""
    depth = np.asarray(depth)
    lateral = depth * pixel_sigma / eye.focal_px()
    return np.stack([lateral, lateral, stereo_depth_sigma(depth, eye, pixel_sigma) / n_water], axis=-1)


def constant_correction_errors(world: WorldParams, eye: EyeParams,
                               bins_deg: tuple[float, ...] = (0, 10, 20, 30, 40, 48.6),
                               samples: int = 41) -> list[dict]:
    """How far assumption 7's constant correction lands from the truth, by apparent off-axis angle.

    A deterministic grid over the creature's depth band (eye depths), the insects' height band and
    horizontal distances, seen noise-free through exact refraction, triangulated with ``"constant"``.
    Returns one row per angle bin: the worst 3D error and the worst height error (m) in it.
    """
    body_lo, body_hi = world.body_depth
    a4 = CreatureParams().a4
    depths = np.linspace(body_lo, body_hi, 7) + a4 + eye.eye_height
    heights = np.linspace(*world.insect_height, 5)
    rho = np.linspace(0.0, world.arena_half_width, samples)
    D, Hh, R = np.meshgrid(depths, heights, rho, indexing="ij")
    D, Hh, R = D.ravel(), Hh.ravel(), R.ravel()
    head = np.stack([np.zeros_like(D), np.zeros_like(D), D - eye.eye_height], axis=-1)
    eyes = eye_positions(head, eye)
    pts = np.stack([R, np.zeros_like(R), Hh], axis=-1)[:, None, :]
    w = world.replace(refraction=True)
    uv, _, front = project(eyes, pts, np.ones((len(D), 1), bool), w, eye)
    est, valid = triangulate(uv, eyes, eye, "constant", w.n_water)
    # apparent angle off the optical axis, from the left eye's pixel
    d = pixel_rays(uv, eye)[:, 0, 0, :]
    angle = np.degrees(np.arccos(np.clip(d[:, 2], -1, 1)))
    err = np.linalg.norm(est[:, 0] - pts[:, 0], axis=-1)
    dz = np.abs(est[:, 0, 2] - pts[:, 0, 2])
    rows = []
    for lo, hi in zip(bins_deg[:-1], bins_deg[1:], strict=True):
        sel = (angle >= lo) & (angle < hi) & valid[:, 0] & front[:, 0]
        if sel.any():
            rows.append({"angle_deg": (lo, hi), "n": int(sel.sum()), "max_error_m": float(err[sel].max()),
                         "max_height_error_m": float(dz[sel].max()),
                         "median_error_m": float(np.median(err[sel]))})
    return rows

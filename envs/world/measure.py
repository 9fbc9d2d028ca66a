"""What the eyes report: noisy, quantized stereo pixels, visibility, and optical flow."""

from __future__ import annotations

from collections import namedtuple
from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np

from .insects import InsectState
from .optics import (  # noqa: F401  (re-exported)
    EYE_RECORD,
    Scene,
    eye_positions,
    eye_record,
    leaves_batch,
    project_eye,
    project_one,
    surface_batch,
)
from .params import EyeParams, WorldParams

# One env's measurement as the kernels write it: uv (K, 4) px, vis (K,), dist (K, 2) m and front (K,) as in
# `StereoMeasurement` (front: in front of both eyes and hidden from neither, `project_one`)
Sight = namedtuple("Sight", ["uv", "vis", "dist", "front"])
# what each eye sees on its own (`measure_eyes_one`): uv (K, 4) px its measured pixels, vis (K, 2) uint8
EyeSight = namedtuple("EyeSight", ["uv", "vis"])


class StereoMeasurement(NamedTuple):
    uv: np.ndarray  # (B, K, 4) px: uL, vL, uR, vR at the eyes' resolution; 0 where not visible
    visible: np.ndarray  # (B, K) bool: alive, in front of both eyes and inside both images
    distance: np.ndarray  # (B, K, 2) m: apparent distance to each eye (noise-free), for blob sizes
    eyes: np.ndarray  # (B, 2, 3) m: where the eyes were


@numba.njit(cache=True, inline="always")
def _measured(px, noise, quantize):
    """A projected pixel coordinate as the eye measures it: plus its noise, then (quantize) the pixel centre."""
    x = px + noise
    if quantize:
        x = np.floor(x) + 0.5
    return x


@numba.njit(cache=True)
def measure_one(eyes, pts, alive, noise, cam, scene, out):
    """One env's measurement into the `Sight` ``out``: projection, additive pixel noise (K, 4), quantization,
    visibility. ``cam`` is an `EYE_RECORD`, ``scene`` a `Scene` (`envs.world.optics.project_one`)."""
    quantize, size = cam.quantize, cam.resolution
    uv, vis, dist, front = out
    project_one(eyes, pts, alive, cam, scene, uv, dist, front)
    for k in range(pts.shape[0]):
        ok = alive[k] and front[k]
        for j in range(4):
            x = _measured(uv[k, j], noise[k, j], quantize)
            uv[k, j] = x
            ok = ok and 0.0 <= x < size
        vis[k] = ok
        if not ok:
            for j in range(4):
                uv[k, j] = 0.0


@numba.njit(cache=True)
def measure_eyes_one(eyes, pts, alive, noise, cam, scene, out, each):
    """`measure_one` (the same ``out``, bit for bit), and what each eye sees on its own, the `EyeSight`
    ``each``: uv (K, 4) px the measured pixels (noise, quantization) before the both-eye test, vis (K, 2)
    uint8: eye e sees insect k (alive, in front of eye e, its pixel inside eye e's image; 0 pixels where
    not). Only the ``measurements`` observation reads ``each``: an insect one eye sees is a detection of that
    eye, whether or not the other sees it."""
    quantize, size = cam.quantize, cam.resolution
    uv, vis, dist, front = out
    eye_uv, eye_vis = each
    d = np.empty(5)
    for k in range(pts.shape[0]):
        front[k] = False
        vis[k] = False
        if not alive[k]:
            for j in range(4):
                uv[k, j] = 0.0
                eye_uv[k, j] = 0.0
            dist[k, 0] = 0.0
            dist[k, 1] = 0.0
            eye_vis[k, 0] = 0
            eye_vis[k, 1] = 0
            continue
        both = True
        for e in range(2):
            seen = project_eye(eyes, e, pts, k, cam, scene, uv, dist, d)
            both = both and seen
            for j in range(2 * e, 2 * e + 2):
                x = _measured(uv[k, j], noise[k, j], quantize)
                uv[k, j] = x
                seen = seen and 0.0 <= x < size
            eye_vis[k, e] = 1 if seen else 0
            for j in range(2 * e, 2 * e + 2):
                eye_uv[k, j] = uv[k, j] if seen else 0.0
        front[k] = both
        vis[k] = eye_vis[k, 0] == 1 and eye_vis[k, 1] == 1
        if not vis[k]:
            for j in range(4):
                uv[k, j] = 0.0


@numba.njit(cache=True, parallel=True)
def _measure_batch(eyes, pts, alive, noise, cam, scene, out):
    """`measure_one` over a batch: ``scene`` a `Scene` and ``out`` a `Sight` of batched arrays (env b's at
    index b)."""
    surf, leaves, canopy = scene
    uv, vis, dist, front = out
    for b in numba.prange(pts.shape[0]):  # cam[0] inside the loop: numba's parfors pass no record across
        measure_one(eyes[b], pts[b], alive[b], noise[b], cam[0], Scene(surf[b], leaves[b], canopy[b]),
                    Sight(uv[b], vis[b], dist[b], front[b]))


def pixel_noise(rng: np.random.Generator | Sequence[np.random.Generator], shape: tuple[int, ...],
                sigma: float) -> np.ndarray:
    """Gaussian pixel noise (B, K, 4): from one Generator, or one Generator per env (row b from rng[b])."""
    out = np.zeros(shape)
    if sigma == 0:
        return out
    if isinstance(rng, np.random.Generator):
        rng.standard_normal(out=out)
    else:
        for b, g in enumerate(rng):
            g.standard_normal(out=out[b])
    out *= sigma
    return out


def measure(rng: np.random.Generator | Sequence[np.random.Generator], head: np.ndarray,
            insects: InsectState, world: WorldParams, eye: EyeParams,
            surface: np.ndarray | None = None, leaves: np.ndarray | None = None,
            canopy: np.ndarray | None = None) -> StereoMeasurement:
    """Stereo pixel measurements of every insect from eyes on the given heads (B, 3), through the flat
    surface or each env's ``surface`` now (B, N_WAVES, 4; `envs.world.surface.surface_at`), past each env's
    floating ``leaves`` now (B, n, 2; `envs.world.leaves.leaves_at`), against each env's ``canopy`` (B, m, 2;
    `envs.world.canopy`).

    Gaussian pixel noise of std ``eye.pixel_noise`` (drawn for every slot, so the draw count is fixed; from
    ``rng``, or from ``rng[b]`` for env b), then optional quantization to pixel centres. An insect is
    visible when it is alive, in front of both eyes and its measured pixels fall inside both images.
    """
    if not isinstance(rng, np.random.Generator) and not (
            isinstance(rng, Sequence) and all(isinstance(g, np.random.Generator) for g in rng)):
        raise ValueError(f"rng must be a numpy Generator (or one per env), got {type(rng).__name__}")
    head = np.asarray(head, dtype=float)
    B, K = insects.pos.shape[:2]
    if head.shape != (B, 3):
        raise ValueError(f"head must have shape ({B}, 3), got {head.shape}")
    eyes = eye_positions(head, eye)
    surf, lv, cn = surface_batch(surface, B), leaves_batch(leaves, B), leaves_batch(canopy, B, "canopy")
    noise = pixel_noise(rng, (B, K, 4), eye.pixel_noise)
    uv = np.empty((B, K, 4))
    vis = np.empty((B, K), dtype=np.bool_)
    dist = np.empty((B, K, 2))
    front = np.empty((B, K), dtype=np.bool_)
    pos = np.ascontiguousarray(insects.pos, dtype=np.float64)
    _measure_batch(eyes, pos, np.ascontiguousarray(insects.alive), noise, eye_record(world, eye), Scene(surf, lv, cn),
                   Sight(uv, vis, dist, front))
    return StereoMeasurement(uv, vis, dist, eyes)


@numba.njit(cache=True)
def flow_one(uv_old, vis_old, uv, vis, inv_dt, flow):
    """Optical flow, for the env kernel and `optical_flow` alike: image velocity flow (K, 4) px/s of each
    insect seen in both frames (uv_old, vis_old then uv, vis; inv_dt = 1 / frame interval), 0 elsewhere."""
    for k in range(uv.shape[0]):
        both = vis_old[k] and vis[k]
        for j in range(uv.shape[1]):
            flow[k, j] = (uv[k, j] - uv_old[k, j]) * inv_dt if both else 0.0


@numba.njit(cache=True)
def _flow_batch(uv_old, vis_old, uv, vis, inv_dt, flow):
    for b in range(uv.shape[0]):
        flow_one(uv_old[b], vis_old[b], uv[b], vis[b], inv_dt, flow[b])


def optical_flow(prev: StereoMeasurement, now: StereoMeasurement, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Image velocity (B, K, 4) in px/s of each insect seen in both frames, and that mask (B, K)."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be > 0 s, got {dt!r}")
    valid = prev.visible & now.visible
    flow = np.empty(np.shape(now.uv))
    _flow_batch(np.ascontiguousarray(prev.uv, dtype=np.float64), np.ascontiguousarray(prev.visible),
                np.ascontiguousarray(now.uv, dtype=np.float64), np.ascontiguousarray(now.visible), 1.0 / dt, flow)
    return flow, valid

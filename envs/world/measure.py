"""What the eyes report: noisy, quantized stereo pixels, visibility, and optical flow."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .insects import InsectState
from .optics import eye_positions, project
from .params import EyeParams, WorldParams


class StereoMeasurement(NamedTuple):
    uv: np.ndarray  # (B, K, 4) px: uL, vL, uR, vR at the eyes' resolution; 0 where not visible
    visible: np.ndarray  # (B, K) bool: alive, in front of both eyes and inside both images
    distance: np.ndarray  # (B, K, 2) m: apparent distance to each eye (noise-free), for blob sizes
    eyes: np.ndarray  # (B, 2, 3) m: where the eyes were


def measure(rng: np.random.Generator, head: np.ndarray, insects: InsectState, world: WorldParams,
            eye: EyeParams) -> StereoMeasurement:
    """Stereo pixel measurements of every insect from eyes on the given heads (B, 3).

    Gaussian pixel noise of std ``eye.pixel_noise`` (drawn from ``rng`` for every slot, so the draw count
    is fixed), then optional quantization to pixel centres. An insect is visible when it is alive, in front
    of both eyes and its measured pixels fall inside both images.
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    head = np.asarray(head, dtype=float)
    if head.shape != (insects.pos.shape[0], 3):
        raise ValueError(f"head must have shape ({insects.pos.shape[0]}, 3), got {head.shape}")
    eyes = eye_positions(head, eye)
    uv, dist, front = project(eyes, insects.pos, insects.alive, world, eye)
    if eye.pixel_noise > 0:
        uv = uv + rng.normal(0.0, eye.pixel_noise, size=uv.shape)
    if eye.quantize:
        uv = np.floor(uv) + 0.5
    size = eye.resolution
    inside = ((uv >= 0) & (uv < size)).all(axis=-1)
    visible = insects.alive & front & inside
    uv = np.where(visible[..., None], uv, 0.0)
    return StereoMeasurement(uv, visible, dist, eyes)


def optical_flow(prev: StereoMeasurement, now: StereoMeasurement, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Image velocity (B, K, 4) in px/s of each insect seen in both frames, and that mask (B, K)."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be > 0 s, got {dt!r}")
    valid = prev.visible & now.visible
    flow = np.where(valid[..., None], (now.uv - prev.uv) / dt, 0.0)
    return flow, valid

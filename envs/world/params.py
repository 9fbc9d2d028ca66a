"""Parameters of the perception world: water, arena, insects and the two eyes (SI units).

Geometry (world frame of `envs.creature`: z up, water surface at z = 0):

* the creature's body centre stays in the depth band ``body_depth`` = [-0.30, -0.12] m (assumption 7: a
  narrow band, so refraction is nearly constant); its eyes sit ``eye_height`` above the first tongue joint,
  i.e. at z = body z + a4 + eye_height, in [-0.20, -0.02] m by default;
* insects fly in the box |x|, |y| <= ``arena_half_width`` = 0.5 m, at heights ``insect_height`` =
  [0.03, 0.10] m above the surface (a retracted tongue on a fully raised jaw reaches 0.01 m, so only a
  strike can catch). Every such insect is within tongue reach: with the body right below it at
  the top of the depth band, the head is 2 cm under water and jaw + tongue reach 0.18 m straight up;
* the body may swim ``body_margin`` beyond the insect box, so it can also strike from the side.

Eyes: two identical pinhole cameras, ``baseline`` apart along world y (left eye at -y), both looking straight
up (the report's body only translates, so they always do: assumption 6). Camera axes: x_c = world +y,
y_c = world -x, z_c = world +z. The eyes resolve ``resolution`` pixels across a ``fov_deg`` field of view;
the rendered eye images (for pixel agents) use the same field of view at ``image_size`` pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

N_WATER = 1.333  # refractive index of water (air = 1)


def _check(cls_name: str, name: str, ok: bool, value: object, what: str) -> None:
    if not ok:
        raise ValueError(f"{cls_name}.{name} {what}, got {value!r}")


@dataclass(frozen=True)
class EyeParams:
    baseline: float = 0.03  # m between the eye centres (a frog's head width)
    fov_deg: float = 110.0  # full field of view across the image, deg (Snell's window is 97.2 deg)
    resolution: int = 256  # pixels across, for the feature measurements (square sensor)
    image_size: int = 64  # pixels across, for the rendered eye images
    eye_height: float = 0.0  # m above the first tongue joint (frame 4 origin)
    pixel_noise: float = 0.0  # std of the Gaussian pixel noise on measurements, px (at `resolution`)
    quantize: bool = False  # round measured pixels to pixel centres

    def __post_init__(self) -> None:
        n = "EyeParams"
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float):
                _check(n, f.name, math.isfinite(v), v, "must be finite")
        _check(n, "baseline", self.baseline > 0, self.baseline, "must be > 0 m")
        _check(n, "fov_deg", 0 < self.fov_deg < 180, self.fov_deg, "must be in (0, 180) degrees")
        _check(n, "resolution", isinstance(self.resolution, int) and self.resolution >= 8,
               self.resolution, "must be an integer >= 8")
        _check(n, "image_size", isinstance(self.image_size, int) and self.image_size >= 8,
               self.image_size, "must be an integer >= 8")
        _check(n, "pixel_noise", self.pixel_noise >= 0, self.pixel_noise, "must be >= 0 px")

    def focal_px(self, size: int | None = None) -> float:
        """Focal length in pixels for an image ``size`` pixels across (default: `resolution`)."""
        size = self.resolution if size is None else size
        return 0.5 * size / math.tan(math.radians(0.5 * self.fov_deg))

    def replace(self, **changes: object) -> EyeParams:
        return replace(self, **changes)


@dataclass(frozen=True)
class WorldParams:
    n_water: float = N_WATER
    refraction: bool = True  # bend rays at the surface (False: straight lines, for tests and ablations)
    arena_half_width: float = 0.5  # m, insects fly in |x|, |y| <= this
    body_margin: float = 0.1  # m the body may swim beyond the insect box
    insect_height: tuple[float, float] = (0.03, 0.10)  # m above the surface
    body_depth: tuple[float, float] = (-0.30, -0.12)  # m, world z band of the body centre
    n_insects: tuple[int, int] = (1, 1)  # inclusive range of insects per episode
    max_insects: int = 8  # K: slots in every array
    speed: tuple[float, float] = (0.0, 0.0)  # m/s, range of horizontal insect speeds (0 = static)
    climb_speed: float = 0.0  # m/s, max |vertical speed|
    boundary: str = "bounce"  # "bounce" off the arena walls, or "leave" (the insect is lost)
    capture_radius: float = 0.01  # m, tongue tip to insect centre for a catch (assumption 4)
    insect_radius: float = 0.004  # m, body radius of an insect (sets its blob size in the images)

    def __post_init__(self) -> None:
        n = "WorldParams"
        _check(n, "n_water", math.isfinite(self.n_water) and self.n_water >= 1.0, self.n_water,
               "must be >= 1")
        for name in ("arena_half_width", "capture_radius", "insect_radius"):
            v = getattr(self, name)
            _check(n, name, math.isfinite(v) and v > 0, v, "must be > 0 m")
        _check(n, "body_margin", math.isfinite(self.body_margin) and self.body_margin >= 0,
               self.body_margin, "must be >= 0 m")
        lo, hi = self.insect_height
        _check(n, "insect_height", 0 < lo <= hi, self.insect_height, "must be 0 < low <= high (m)")
        lo, hi = self.body_depth
        _check(n, "body_depth", lo <= hi < 0, self.body_depth, "must be low <= high < 0 (m)")
        _check(n, "max_insects", isinstance(self.max_insects, int) and self.max_insects >= 1,
               self.max_insects, "must be an integer >= 1")
        lo, hi = self.n_insects
        _check(n, "n_insects", 1 <= lo <= hi, self.n_insects, "must be 1 <= low <= high")
        _check(n, "n_insects", hi <= self.max_insects, self.n_insects,
               f"must not exceed max_insects = {self.max_insects}")
        lo, hi = self.speed
        _check(n, "speed", 0 <= lo <= hi and math.isfinite(hi), self.speed, "must be 0 <= low <= high (m/s)")
        _check(n, "climb_speed", math.isfinite(self.climb_speed) and self.climb_speed >= 0,
               self.climb_speed, "must be >= 0 m/s")
        _check(n, "boundary", self.boundary in ("bounce", "leave"), self.boundary,
               "must be 'bounce' or 'leave'")

    def replace(self, **changes: object) -> WorldParams:
        return replace(self, **changes)

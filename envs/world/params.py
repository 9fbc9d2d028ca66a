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
from dataclasses import dataclass, replace

import numpy as np

N_WATER = 1.333  # refractive index of water (air = 1)


# physical bounds on the world's parameters (docs/env.md, "Arguments"): what a pond, a frog and its insects allow
MAX_INSECT_SPEED = 10.0  # m/s, horizontal or vertical: the fastest insects (dragonflies) fly about 10 m/s
MAX_FLIGHT_SIGMA = 2.0  # m/s, erratic flight's velocity std: 20x swarming midges', above a housefly's cruise
MAX_FLIGHT_RATE = 100.0  # 1/s, erratic flight's decorrelation rate: a 10 ms correlation time
# the velocity an erratic insect is checked against, in standard deviations (a 10-sigma Gaussian draw has a
# probability of 1e-23: one bounce per step holds with it, docs/env.md "Arguments")
FLIGHT_SIGMAS = 10.0
MAX_ARENA = 10.0  # m, arena_half_width and body_margin: a pond; the body (0.5 m/s at most) crosses 10 m in 20 s
MAX_DEPTH = 10.0  # m, deepest body_depth: a pond
MAX_N_WATER = 2.0  # refractive index: no clear liquid exceeds about 1.8
MAX_RADIUS = 0.05  # m, capture_radius and insect_radius: a 10 cm insect, a tongue pad 10 cm across
MAX_STICK_SPEED = 10.0  # m/s: past any tongue's strike (the creature's reaches about 2.5 m/s)
MAX_STICK_TIME = 0.5  # s: 25 control periods; a frog's whole pull-in lasts up to about 1 s
MAX_INSECT_SLOTS = 64  # max_insects: the features observation has 9 values per slot
MAX_BASELINE = 0.1  # m between the eyes: a frog's are 1-3 cm apart, the default body is 5.7 cm across
MAX_RESOLUTION = 4096  # px across the eyes' sensor
MAX_WAVE_SLOPE = 0.5  # rms surface slope: far past breaking wind seas (Cox & Munk 1954: ~0.25 at 14 m/s wind)
MIN_WAVELENGTH = 0.005  # m
MAX_LATENCY = 1.0  # s: EyeParams.latency
MAX_DETECT_PX = 16.0  # px: EyeParams.detect_px (an insect must fill a sixteenth of a 256 px image: all but blind)
MAX_LEAF_COVER = 0.9  # a surface all but closed by leaves
LEAF_CELL = 0.5  # m: the period of the floating leaves' pattern (`envs.world.leaves`)
MAX_LEAVES = 64  # leaf discs per cell: the state record's slots
CANOPY_CELL = 2.0  # m: the period of the canopy's pattern overhead (`envs.world.canopy`)
MAX_CANOPY = 64  # canopy discs per cell: the state record's slots
MAX_CANOPY_COVER = 0.6  # WorldParams.canopy_cover
MAX_PREY_VALUE = 100.0  # WorldParams.large_value and large_speed: a dragonfly over a midge is of this order
MAX_CANOPY_HEIGHT = 30.0  # m: WorldParams.canopy_height, a tall tree
N_WAVES = 3  # plane waves on a wavy surface (`envs.world.surface`): wave_lengths holds one each
MAX_CURRENT = 1.0  # m/s: WorldParams' current speeds
MAX_IMAGE_SIZE = 512  # px across the rendered eye images (pixels observation: 2 x S x S bytes)


def _check(cls_name: str, name: str, ok: bool, value: object, what: str) -> None:
    if not ok:
        raise ValueError(f"{cls_name}.{name} {what}, got {value!r}")


def _is_real(v: object) -> bool:
    """A finite real number (bool excluded: True is not a length)."""
    return isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool | np.bool_) \
        and math.isfinite(v)


def _is_int(v: object) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_)


def _is_bool(v: object) -> bool:
    """True/False (or 1/0); anything else, such as the string "false", would silently mean True."""
    return isinstance(v, bool | np.bool_) or (_is_int(v) and v in (0, 1))


def _pair(obj: object, name: str, what: str, scalar: bool = True) -> tuple:
    """The (low, high) range ``name`` of ``obj`` as a tuple; with ``scalar``, one number x stands for (x, x).

    Anything else than two numbers is a ValueError saying ``what`` the range must be. A valid pair given as
    a tuple is kept as it is (the same object: nothing about a valid config changes).
    """
    cls_name, value = type(obj).__name__, getattr(obj, name)
    if scalar and isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_):
        pair = (value, value)
    elif isinstance(value, str | bytes | dict) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"{cls_name}.{name} must be {what}, got {value!r}")
    else:
        pair = tuple(value)
    if not all(_is_real(v) for v in pair):
        raise ValueError(f"{cls_name}.{name} must be {what}, got {value!r}")
    if not (isinstance(value, tuple) and pair == value):
        object.__setattr__(obj, name, pair)
    return pair


@dataclass(frozen=True)
class EyeParams:
    baseline: float = 0.03  # m between the eye centres (a frog's head width)
    fov_deg: float = 110.0  # full field of view across the image, deg (Snell's window is 97.2 deg)
    resolution: int = 256  # pixels across, for the feature measurements (square sensor)
    image_size: int = 64  # pixels across, for the rendered eye images
    eye_height: float = 0.0  # m above the first tongue joint (frame 4 origin)
    pixel_noise: float = 0.0  # std of the Gaussian pixel noise on measurements, px (at `resolution`)
    quantize: bool = False  # round measured pixels to pixel centres
    latency: float = 0.0  # s from the light reaching the eyes to what they report (rounded to control periods)
    # dim light (the ladder's dusk tier; 0: every insect in view is detected, assumption 5): an eye detects an
    # insect only while its image is at least this many pixels across (at `resolution`; the insect's diameter
    # 2 insect_radius at its apparent distance), so small insects are seen only near (`sight_range`)
    detect_px: float = 0.0

    def __post_init__(self) -> None:
        n = "EyeParams"
        for name in ("baseline", "fov_deg", "eye_height", "pixel_noise", "latency", "detect_px"):
            v = getattr(self, name)
            _check(n, name, _is_real(v), v, "must be a finite number")
        _check(n, "baseline", 0 < self.baseline <= MAX_BASELINE, self.baseline,
               f"must be in (0, {MAX_BASELINE:g}] m (the eyes sit on the head)")
        _check(n, "fov_deg", 0 < self.fov_deg < 180, self.fov_deg, "must be in (0, 180) degrees")
        _check(n, "resolution", _is_int(self.resolution) and 8 <= self.resolution <= MAX_RESOLUTION,
               self.resolution, f"must be an integer in [8, {MAX_RESOLUTION}] px")
        _check(n, "image_size", _is_int(self.image_size) and 8 <= self.image_size <= MAX_IMAGE_SIZE,
               self.image_size, f"must be an integer in [8, {MAX_IMAGE_SIZE}] px")
        _check(n, "pixel_noise", 0 <= self.pixel_noise <= 0.5 * self.resolution, self.pixel_noise,
               f"must be in [0, resolution / 2 = {0.5 * self.resolution:g}] px (wider noise carries no position)")
        _check(n, "quantize", _is_bool(self.quantize), self.quantize, "must be True or False (or 1 / 0)")
        _check(n, "latency", 0 <= self.latency <= MAX_LATENCY, self.latency,
               f"must be in [0, {MAX_LATENCY:g}] s (the eyes' delay; a frog's retina takes tens of ms)")
        _check(n, "detect_px", 0 <= self.detect_px <= MAX_DETECT_PX, self.detect_px,
               f"must be in [0, {MAX_DETECT_PX:g}] px (the smallest insect image an eye detects; 0: any)")

    def focal_px(self, size: int | None = None) -> float:
        """Focal length in pixels for an image ``size`` pixels across (default: `resolution`)."""
        size = self.resolution if size is None else size
        return 0.5 * size / math.tan(math.radians(0.5 * self.fov_deg))

    def sight_range(self, insect_radius: float) -> float:
        """m: the farthest apparent distance at which an eye detects an insect of this radius (its image then
        ``detect_px`` across); 0 for no limit (``detect_px`` 0)."""
        return 2.0 * insect_radius * self.focal_px() / self.detect_px if self.detect_px > 0 else 0.0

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
    # erratic flight (`envs.world.insects`): each velocity component an Ornstein-Uhlenbeck process with zero
    # mean, these stationary standard deviations and decorrelation rate (0: constant velocity, assumption 8)
    flight_sigma: float = 0.0  # m/s, each horizontal component
    flight_sigma_z: float = 0.0  # m/s, the vertical component
    flight_rate: float = 0.0  # 1/s, 1 / the velocity's correlation time
    # evasion (`envs.world.insects.evade_one`, the ladder's evasive tier; 0 distance: none, assumption 8): an
    # insect that sees the tongue tip within evade_distance and closing at >= evade_closing takes off after
    # evade_latency, at evade_speed, 90-180 deg away from the tip, and flees for evade_time (sources: docs/env.md,
    # "The assumption ladder"; the defaults of the last three are inert while evade_distance is 0)
    evade_distance: float = 0.0  # m
    evade_speed: float = 0.0  # m/s
    evade_closing: float = 0.2  # m/s: the tip's approach that counts as looming (a strike, not a slow swim)
    evade_latency: float = 0.03  # s, detection to the escape: a few wingbeats of an in-flight turn (docs/env.md)
    evade_time: float = 0.3  # s of escape flight before the insect calms
    # a wavy surface (`envs.world.surface`, the ladder's waves tier; 0 slope: flat, assumption 7): N_WAVES
    # directional gravity-capillary waves of these wavelengths sharing this rms surface slope
    wave_slope: float = 0.0  # rms slope, sqrt(<|grad eta|^2>)
    wave_lengths: tuple[float, float, float] = (0.025, 0.045, 0.08)  # m: wind ripples on a pond
    # floating leaves (`envs.world.leaves`, the ladder's leaves tier; 0 cover: none, assumption 5): discs on
    # the surface, drifting with it, that hide the insects behind them from the eyes
    leaf_cover: float = 0.0  # fraction of the surface covered
    leaf_radius: float = 0.03  # m: a leaf 6 cm across
    leaf_drift: float = 0.05  # m/s: the surface drift that carries them
    # an overhanging canopy (`envs.world.canopy`, the ladder's canopy tier; 0 cover: open sky, assumption 5):
    # dark discs of foliage at canopy_height; an insect seen against one has no contrast and is not detected
    canopy_cover: float = 0.0  # fraction of the sky (at canopy_height) under foliage
    canopy_radius: float = 0.15  # m: a cluster of leaves 30 cm across
    canopy_height: float = 1.5  # m above the water: branches overhanging a pond
    # two kinds of prey (`envs.world.prey`, the ladder's forage tier; 0 fraction: every insect alike,
    # assumption 9's "the nearest insect is the optimal one"): a large insect is worth large_value small ones
    # and flies large_speed times as fast (horizontally)
    large_fraction: float = 0.0  # chance that an insect is large
    large_value: float = 1.0  # a large insect's value, in small insects
    large_speed: float = 1.0  # its horizontal speed over the small insects' (drawn from ``speed``)
    # water currents on the body (`envs.world.current`, the ladder's current tier; all 0: still water): a
    # surge that starts during the episode, the orbital swing under swell, and band-limited eddies
    current_surge: float = 0.0  # m/s: the surge's speed
    current_swing: float = 0.0  # m/s: the swing's orbital speed
    current_period: float = 2.0  # s: the swell's period
    current_eddies: float = 0.0  # m/s: the eddies' rms speed per component
    # floating debris that looks like prey (`envs.world.debris`, the ladder's debris tier; 0: none, assumption
    # 9's "the nearest insect"): specks on the surface, insect-sized, drifting with the surface water; the eyes
    # see them as they see insects, the tongue takes (and the creature spits out) one it touches, for nothing
    n_debris: int = 0  # pieces in the arena, in the insect slots past n_insects' maximum
    debris_height: float = 0.002  # m above the water: a floating seed's or husk's top
    debris_drift: float = 0.05  # m/s: the surface drift that carries them (the floating leaves')
    boundary: str = "bounce"  # "bounce" off the arena walls, or "leave" (the insect is lost)
    capture_radius: float = 0.01  # m, tongue tip to insect centre for a catch (assumption 4)
    # the tongue's adhesion needs an impact and a contact (`envs.world.insects.capture_segment`; both 0: any
    # touch catches, assumption 4): the tip must reach the capture sphere moving into the insect at
    # >= stick_speed (`impact_speed`), then stay within it for stick_time
    stick_speed: float = 0.0  # m/s
    stick_time: float = 0.0  # s
    insect_radius: float = 0.004  # m, body radius of an insect (sets its blob size in the images)

    def __post_init__(self) -> None:
        n = "WorldParams"
        for name in ("n_water", "arena_half_width", "body_margin", "climb_speed", "capture_radius",
                     "insect_radius", "flight_sigma", "flight_sigma_z", "flight_rate", "evade_distance",
                     "evade_closing", "evade_latency", "evade_speed", "evade_time", "wave_slope",
                     "leaf_cover", "leaf_radius", "leaf_drift", "canopy_cover", "canopy_radius",
                     "canopy_height", "large_fraction", "large_value", "large_speed", "current_surge",
                     "current_swing", "current_period", "current_eddies", "debris_height", "debris_drift",
                     "stick_speed", "stick_time"):
            v = getattr(self, name)
            _check(n, name, _is_real(v), v, "must be a finite number")
        _check(n, "n_water", 1.0 <= self.n_water <= MAX_N_WATER, self.n_water,
               f"must be in [1, {MAX_N_WATER:g}] (a refractive index; water is 1.333)")
        _check(n, "refraction", _is_bool(self.refraction), self.refraction, "must be True or False (or 1 / 0)")
        _check(n, "arena_half_width", 0 < self.arena_half_width <= MAX_ARENA, self.arena_half_width,
               f"must be in (0, {MAX_ARENA:g}] m")
        _check(n, "body_margin", 0 <= self.body_margin <= MAX_ARENA, self.body_margin,
               f"must be in [0, {MAX_ARENA:g}] m")
        for name in ("capture_radius", "insect_radius"):
            v = getattr(self, name)
            _check(n, name, 0 < v <= MAX_RADIUS, v, f"must be in (0, {MAX_RADIUS:g}] m")
        what = "a (min, max) pair or one number with 0 < min <= max (m above the water)"
        lo, hi = _pair(self, "insect_height", what)
        _check(n, "insect_height", 0 < lo <= hi, self.insect_height, f"must be {what}")
        what = f"a (min, max) pair with -{MAX_DEPTH:g} <= min < max < 0 (m, the band the body centre swims in)"
        lo, hi = _pair(self, "body_depth", what, scalar=False)
        _check(n, "body_depth", -MAX_DEPTH <= lo < hi < 0, self.body_depth, f"must be {what}")
        _check(n, "max_insects", _is_int(self.max_insects) and 1 <= self.max_insects <= MAX_INSECT_SLOTS,
               self.max_insects, f"must be an integer in [1, {MAX_INSECT_SLOTS}]")
        what = f"a (min, max) pair of integers or one integer with 1 <= min <= max <= max_insects = {self.max_insects}"
        lo, hi = _pair(self, "n_insects", what)
        _check(n, "n_insects", _is_int(lo) and _is_int(hi) and 1 <= lo <= hi <= self.max_insects,
               self.n_insects, f"must be {what}")
        what = f"a (min, max) pair or one number with 0 <= min <= max <= {MAX_INSECT_SPEED:g} m/s"
        lo, hi = _pair(self, "speed", what)
        _check(n, "speed", 0 <= lo <= hi <= MAX_INSECT_SPEED, self.speed, f"must be {what}")
        _check(n, "climb_speed", 0 <= self.climb_speed <= MAX_INSECT_SPEED, self.climb_speed,
               f"must be in [0, {MAX_INSECT_SPEED:g}] m/s")
        _check(n, "boundary", isinstance(self.boundary, str) and self.boundary in ("bounce", "leave"),
               self.boundary, "must be 'bounce' or 'leave'")
        for name in ("flight_sigma", "flight_sigma_z"):
            v = getattr(self, name)
            _check(n, name, 0 <= v <= MAX_FLIGHT_SIGMA, v, f"must be in [0, {MAX_FLIGHT_SIGMA:g}] m/s (a standard "
                   f"deviation of erratic flight; houseflies cruise at 1-2 m/s)")
        _check(n, "flight_rate", 0 <= self.flight_rate <= MAX_FLIGHT_RATE, self.flight_rate,
               f"must be in [0, {MAX_FLIGHT_RATE:g}] /s (1 / the flight velocity's correlation time; 10 ms is "
               f"already white noise at the 50 Hz step)")
        _check(n, "evade_distance", 0 <= self.evade_distance <= MAX_ARENA, self.evade_distance,
               f"must be in [0, {MAX_ARENA:g}] m (0: the insects never evade)")
        for name, top, unit in (("evade_closing", MAX_INSECT_SPEED, "m/s"), ("evade_latency", 1.0, "s"),
                                ("evade_speed", MAX_INSECT_SPEED, "m/s"), ("evade_time", 10.0, "s")):
            v = getattr(self, name)
            _check(n, name, 0 <= v <= top, v, f"must be in [0, {top:g}] {unit}")
        _check(n, "wave_slope", 0 <= self.wave_slope <= MAX_WAVE_SLOPE, self.wave_slope,
               f"must be in [0, {MAX_WAVE_SLOPE:g}] (an rms surface slope; wind seas reach about 0.25)")
        what = (f"{N_WAVES} wavelengths in [{MIN_WAVELENGTH:g}, {MAX_ARENA:g}] m (gravity-capillary waves "
                f"shorter than {MIN_WAVELENGTH:g} m are damped within centimetres)")
        v = self.wave_lengths
        ok = (not isinstance(v, str | bytes | dict) and hasattr(v, "__len__") and len(v) == N_WAVES
              and all(_is_real(x) and MIN_WAVELENGTH <= x <= MAX_ARENA for x in v))
        _check(n, "wave_lengths", ok, v, f"must be {what}")
        if ok and not isinstance(v, tuple):
            object.__setattr__(self, "wave_lengths", tuple(v))
        _check(n, "leaf_cover", 0 <= self.leaf_cover <= MAX_LEAF_COVER, self.leaf_cover,
               f"must be in [0, {MAX_LEAF_COVER:g}] (the fraction of the surface under leaves)")
        _check(n, "leaf_radius", 0.002 <= self.leaf_radius <= 0.1, self.leaf_radius,
               "must be in [0.002, 0.1] m (duckweed fronds to small lily pads)")
        _check(n, "leaf_drift", 0 <= self.leaf_drift <= 1.0, self.leaf_drift,
               "must be in [0, 1] m/s (a surface drift: a few % of the wind speed)")
        _check(n, "canopy_cover", 0 <= self.canopy_cover <= MAX_CANOPY_COVER, self.canopy_cover,
               f"must be in [0, {MAX_CANOPY_COVER:g}] (the fraction of the sky under foliage)")
        _check(n, "canopy_radius", 0.02 <= self.canopy_radius <= 0.5, self.canopy_radius,
               "must be in [0.02, 0.5] m")
        _check(n, "canopy_cover", self.n_canopy <= MAX_CANOPY, self.canopy_cover,
               f"with canopy_radius = {self.canopy_radius:g} m needs {self.n_canopy} discs per {CANOPY_CELL:g} m "
               f"cell, more than the {MAX_CANOPY} the state holds (larger discs, or less cover)")
        _check(n, "leaf_cover", self.n_leaves <= MAX_LEAVES, self.leaf_cover,
               f"with leaf_radius = {self.leaf_radius:g} m needs {self.n_leaves} leaves per {LEAF_CELL:g} m cell, more "
               f"than the {MAX_LEAVES} the state holds (larger leaves, or less cover)")
        _check(n, "large_fraction", 0 <= self.large_fraction <= 1, self.large_fraction,
               "must be in [0, 1] (the chance that an insect is large)")
        _check(n, "large_value", 1 <= self.large_value <= MAX_PREY_VALUE, self.large_value,
               f"must be in [1, {MAX_PREY_VALUE:g}] (a large insect's value, in small insects)")
        _check(n, "large_speed", 1 <= self.large_speed <= MAX_PREY_VALUE, self.large_speed,
               f"must be in [1, {MAX_PREY_VALUE:g}] (a large insect's speed over a small one's)")
        for name in ("current_surge", "current_swing", "current_eddies"):
            v = getattr(self, name)
            _check(n, name, 0 <= v <= MAX_CURRENT, v, f"must be in [0, {MAX_CURRENT:g}] m/s (a fast stream; the "
                   f"body's actuators hold about 0.9 m/s of current)")
        _check(n, "current_period", 0.5 <= self.current_period <= 20.0, self.current_period,
               "must be in [0.5, 20] s (a swell's period)")
        free = self.max_insects - self.n_insects[1]
        _check(n, "n_debris", _is_int(self.n_debris) and 0 <= self.n_debris <= free, self.n_debris,
               f"must be an integer in [0, {free}] (the insect slots past n_insects' maximum {self.n_insects[1]}, "
               f"of max_insects = {self.max_insects}, hold the debris)")
        _check(n, "stick_speed", 0 <= self.stick_speed <= MAX_STICK_SPEED, self.stick_speed,
               f"must be in [0, {MAX_STICK_SPEED:g}] m/s (the impact a catch needs; frogs' tongues strike at "
               f"a few m/s)")
        _check(n, "stick_time", 0 <= self.stick_time <= MAX_STICK_TIME, self.stick_time,
               f"must be in [0, {MAX_STICK_TIME:g}] s (the contact a catch needs after its impact; frogs' "
               f"tongues hold prey for tens of ms before they pull)")
        _check(n, "debris_drift", 0 <= self.debris_drift <= 1.0, self.debris_drift,
               "must be in [0, 1] m/s (a surface drift: a few % of the wind speed)")
        if self.debris:  # (inert without debris, whatever the insects' heights)
            _check(n, "debris_height", 0 < self.debris_height < self.insect_height[0], self.debris_height,
                   f"must be in (0, {self.insect_height[0]:g}) m (on the water, below the insects' height band)")
            _check(n, "n_debris", not self.waves, self.n_debris,
                   f"needs a flat surface: the specks lie at a fixed debris_height and would not ride a wavy one "
                   f"(wave_slope = {self.wave_slope:g})")
        if self.canopy:  # (inert under an open sky, whatever the insects' heights)
            _check(n, "canopy_height", self.insect_height[1] < self.canopy_height <= MAX_CANOPY_HEIGHT,
                   self.canopy_height, f"must be above the insects' height band ({self.insect_height[1]:g} m) and "
                   f"at most {MAX_CANOPY_HEIGHT:g} m")
        if self.evasive:
            _check(n, "evade_time", self.evade_time > 0, self.evade_time, "must be > 0 s for evading insects")

    @property
    def erratic(self) -> bool:
        """The insects' velocities follow the Ornstein-Uhlenbeck process (the ladder's erratic flight)."""
        return self.flight_rate > 0

    @property
    def evasive(self) -> bool:
        """The insects escape a looming tongue tip (the ladder's evasive tier)."""
        return self.evade_distance > 0

    @property
    def n_leaves(self) -> int:
        """Leaf discs per `LEAF_CELL` square covering the fraction ``leaf_cover`` on average (overlapping discs
        cover 1 - exp(-n pi r^2 / cell^2): a Boolean model); 0 without leaves."""
        if not self.leaves:
            return 0
        return max(1, round(-math.log1p(-self.leaf_cover) * LEAF_CELL**2 / (math.pi * self.leaf_radius**2)))

    @property
    def n_canopy(self) -> int:
        """Canopy discs per `CANOPY_CELL` square covering the fraction ``canopy_cover`` on average (the
        leaves' Boolean model); 0 under an open sky."""
        if not self.canopy:
            return 0
        return max(1, round(-math.log1p(-self.canopy_cover) * CANOPY_CELL**2 / (math.pi * self.canopy_radius**2)))

    @property
    def top_speed(self) -> float:
        """m/s: the fastest horizontal speed an insect is spawned with (a large insect's, with prey kinds)."""
        return self.speed[1] * (self.large_speed if self.prey_kinds else 1.0)

    @property
    def current(self) -> bool:
        """The water moves (the ladder's current tier)."""
        return self.current_surge > 0 or self.current_swing > 0 or self.current_eddies > 0

    @property
    def prey_kinds(self) -> bool:
        """Some insects are large prey (the ladder's forage tier): the insects' values differ."""
        return self.large_fraction > 0

    @property
    def debris(self) -> bool:
        """Floating debris that looks like prey (the ladder's debris tier)."""
        return self.n_debris > 0

    @property
    def canopy(self) -> bool:
        """Foliage overhead (the ladder's canopy tier)."""
        return self.canopy_cover > 0

    @property
    def leaves(self) -> bool:
        """Floating leaves cover part of the surface (the ladder's leaves tier)."""
        return self.leaf_cover > 0

    @property
    def waves(self) -> bool:
        """The water surface is wavy (the ladder's waves tier), not flat."""
        return self.wave_slope > 0

    def replace(self, **changes: object) -> WorldParams:
        return replace(self, **changes)

"""The scenario tiers: their one definition (`envs/__init__.py` registers an id for each).

* easy: one static insect near the start, no pixel noise (refraction is physics: always on).
* standard: 1-3 slowly moving insects, 0.5 px noise and quantization.
* hard: 2-5 faster insects that climb and dive and may leave the arena for good, 1 px noise, a wider
  arena, and a heavier, larger (so draggier) tongue tip.

The assumption ladder (docs/env.md, "The assumption ladder"): each ladder tier breaks one named
assumption of the seed report, on its ``base`` tier's world. Its ``severity`` table names the physical
parameters the phenomenon sets, each as (value at severity 0, value at severity 1): severity 0 is the base
tier's world exactly (the values at 0 are the base's), severity 1 the harshest documented setting, and a
severity in between interpolates every named parameter linearly (`tier_params`). ``gym.make(id,
severity=0.5)``; without it, a ladder tier runs at `DEFAULT_SEVERITY`.

* erratic (breaks assumption 8, constant insect velocity): every insect's velocity is an Ornstein-Uhlenbeck
  process (zero mean, stationary standard deviations ``flight_sigma`` horizontally and ``flight_sigma_z``
  vertically, decorrelation rate ``flight_rate`` = 1 / its time constant), the random flight of midges
  swarming over a marker (docs/env.md lists the sources).
* evasive (breaks assumption 8): the erratic tier's flight, and insects that see the tongue tip loom (within
  ``evade_distance``, closing at >= ``evade_closing``) take off after ``evade_latency`` at ``evade_speed``,
  90-180 deg away from it, for ``evade_time`` (`envs.world.insects.evade_one`). No reachability bound: the
  paths depend on the agent.
* waves (breaks assumption 7, a flat surface): three directional gravity-capillary waves of 2.5, 4.5 and
  8 cm move across the surface (`envs.world.surface`) with an rms slope ``wave_slope``; the eyes' rays refract
  at the local normal, so each eye's picture sways and the two eyes' pictures disagree.
* leaves (breaks 5): floating leaf discs drift on the surface and hide the insects whose rays cross under
  them (`envs.world.leaves`).
* latency: the eyes report the scene as it was ``latency`` ago (the state record's ring of past frames).
* dusk (breaks 5): in dim light an eye detects an insect only while its image is at least ``detect_px``
  pixels across, so an insect is seen only within `EyeParams.sight_range` of the eye (0.24 m at severity 1):
  the hunter must search for what it cannot see.
* forage (breaks 9, the nearest insect is the optimal one): a ``large_fraction`` of the insects are large
  prey, worth ``large_value`` small ones, that fly ``large_speed`` times as fast (`envs.world.prey`), and the
  creature's stamina is ``1 / fatigue`` J of actuator work: the episode ends when it is spent, so which
  insects to chase, and how much to spend on each, matters; rows report the value caught.
* current (disturbance and timing): the water moves, a surge starting mid-episode, the orbital swing under
  swell and band-limited eddies (`envs.world.current`), and pushes the body through its drag, which the
  creature's own model of itself (still water) does not know; the eyes report the scene a few frames late.
* debris (breaks 9, every blob is an insect): insect-sized specks float on the surface and drift with it
  (`envs.world.debris`); the eyes see them as they see insects, and the tongue that strikes one takes it for
  nothing (`info["debris_taken"]`).
* canopy (breaks 5): foliage overhangs the pond at ``canopy_height``; an insect an eye sees against it has no
  contrast and is not detected (`envs.world.canopy`). The hiding depends on the viewpoint: the insects flicker
  in and out of each eye's view as the head moves, and the two eyes often disagree.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import UnknownParameterError

DEFAULT_SEVERITY = 1.0  # a ladder id made without `severity`: its phenomenon at full strength

SCENARIOS: dict[str, dict] = {
    "easy": {
        "id": "AmphibianHuntEasy-v1",
        "summary": "one static insect near the start, no pixel noise",
        "max_episode_steps": 500,  # 10 s at 50 Hz
        "params": {
            "n_insects": (1, 1), "speed": (0.0, 0.0), "arena_half_width": 0.2,
            "pixel_noise": 0.0, "quantize": False,
        },
    },
    "standard": {
        "id": "AmphibianHunt-v1",
        "summary": "1-3 slowly moving insects, 0.5 px noise and quantization",
        "max_episode_steps": 1000,  # 20 s
        "params": {
            "n_insects": (1, 3), "speed": (0.0, 0.03), "arena_half_width": 0.4,
            "pixel_noise": 0.5, "quantize": True,
        },
    },
    "hard": {
        "id": "AmphibianHuntHard-v1",
        "summary": "2-5 faster insects that climb, dive and may leave; 1 px noise; a heavier tongue tip",
        "max_episode_steps": 1500,  # 30 s
        "params": {
            "n_insects": (2, 5), "speed": (0.03, 0.10), "climb_speed": 0.02, "arena_half_width": 0.5,
            "boundary": "leave", "pixel_noise": 1.0, "quantize": True,
            "creature": {"m2": 0.003, "tip_radius": 0.0087},  # 3 g at 1100 kg/m^3
        },
    },
    # ---------------------------------------------------------------- the assumption ladder
    "erratic": {
        "id": "AmphibianHuntErratic-v1",
        "base": "standard",
        "breaks": "8: constant insect velocity",
        "mechanism": "Ornstein-Uhlenbeck flight velocity (zero mean), exact at the 50 Hz step",
        # severity 1: swarming midges (Kelley & Ouellette 2013): near-Gaussian, zero-mean velocity components,
        # horizontal ones wider than vertical; velocity decorrelating in a quarter second (docs/env.md)
        "severity": {
            "flight_sigma": (0.0, 0.10),  # m/s, each horizontal velocity component's stationary std
            "flight_sigma_z": (0.0, 0.04),  # m/s, the vertical one's
            "flight_rate": (0.0, 4.0),  # 1/s, decorrelation rate (time constant 0.25 s at severity 1)
        },
    },
    "evasive": {
        "id": "AmphibianHuntEvasive-v1",
        "base": "standard",
        "breaks": "8: constant insect velocity",
        "mechanism": "looming detection of the tongue tip, escape after a latency 90-180 deg away, erratic flight",
        # the escape flight's parameters (docs/env.md, "The assumption ladder"): Card & Dickinson 2008 and
        # Muijres et al. 2014 (Drosophila looming escapes: a takeoff planned over ~200 ms, in-flight banked
        # turns within a few wingbeats), Domenici et al. 2011
        # (escape directions mostly 90-180 deg from the threat)
        # (WorldParams' evade_closing 0.2 m/s, evade_latency 0.03 s and evade_time 0.3 s at every severity)
        "severity": {
            "flight_sigma": (0.0, 0.10),  # m/s: the erratic tier's flight, which the escape then reverts in
            "flight_sigma_z": (0.0, 0.04),  # m/s
            "flight_rate": (0.0, 4.0),  # 1/s
            "evade_distance": (0.0, 0.08),  # m: the tip's distance at detection (0: no evasion)
            "evade_speed": (0.0, 0.5),  # m/s: the escape speed (a fruit fly's flight speed is of this order)
        },
    },
    "waves": {
        "id": "AmphibianHuntWaves-v1",
        "base": "hard",
        "breaks": "7: a flat surface, so one constant refraction correction",
        "mechanism": "three moving gravity-capillary waves; every ray refracts at the local surface normal",
        # severity 1: Cox & Munk 1954's clean-surface mean-square slope 0.003 + 5.12e-3 U at a wind of U = 4 m/s
        # (0.0235: rms slope 0.153) on wind ripples 2.5-8 cm long (docs/env.md)
        "severity": {
            "wave_slope": (0.0, 0.15),  # rms surface slope
        },
    },
    "leaves": {
        "id": "AmphibianHuntLeaves-v1",
        "base": "hard",
        "breaks": "5: stereo vision knows the depth of the whole scene",
        "mechanism": "floating leaves drifting on the surface hide the insects behind them from the eyes",
        "severity": {
            "leaf_cover": (0.0, 0.5),  # fraction of the surface under leaves
        },
    },
    "latency": {
        "id": "AmphibianHuntLatency-v1",
        "base": "hard",
        "breaks": "timing: the eyes report the present",
        "mechanism": "the eyes report the scene as it was a few control periods ago",
        "severity": {
            "latency": (0.0, 0.2),  # s: 10 frames at 50 Hz (Aho et al. 1993: toads reach seconds in dim light)
        },
    },
    "dusk": {
        "id": "AmphibianHuntDusk-v1",
        "base": "hard",
        "breaks": "5: stereo vision knows the depth of the scene (every insect in the arena is in sight)",
        "mechanism": "dim light: an eye detects an insect only while its image is detect_px across, so only near",
        "severity": {
            # px at the eyes' 256 px: an 8 mm insect is seen out to 0.24 m at severity 1 (EyeParams.sight_range)
            "detect_px": (0.0, 3.0),
        },
    },
    "canopy": {
        "id": "AmphibianHuntCanopy-v1",
        "base": "hard",
        "breaks": "5: stereo vision knows the depth of the scene (every insect is a silhouette against the sky)",
        "mechanism": "foliage overhead: an insect seen against it has no contrast, so each eye loses it, by viewpoint",
        "severity": {
            "canopy_cover": (0.0, 0.5),  # fraction of the sky (at canopy_height) under foliage
        },
    },
    "forage": {
        "id": "AmphibianHuntForage-v1",
        "base": "hard",
        "breaks": "9: the nearest insect is the optimal one",
        "mechanism": "large prey worth more that fly faster, and a stamina the actuators' work spends",
        "severity": {
            "large_fraction": (0.0, 0.3),  # chance that an insect is large
            "large_value": (1.0, 5.0),  # its value, in small insects
            "large_speed": (1.0, 1.5),  # its speed over a small one's
            "fatigue": (0.0, 0.5),  # 1/J: stamina spent per joule of actuator work (2 J at severity 1)
        },
    },
    "current": {
        "id": "AmphibianHuntCurrent-v1",
        "base": "hard",
        "breaks": "disturbance and timing: the water is still and the eyes report the present",
        "mechanism": "a surge, a swing and eddies of the water push the body through its drag; the eyes lag",
        "severity": {
            # m/s (docs/env.md): a slow stream's pool, the orbits under a 2 s swell, 15 % turbulence
            "current_surge": (0.0, 0.3),
            "current_swing": (0.0, 0.15),
            "current_eddies": (0.0, 0.05),
            "latency": (0.0, 0.06),  # s: 3 frames at 50 Hz (the latency tier's 0.2 s is its own rung)
        },
    },
    "debris": {
        "id": "AmphibianHuntDebris-v1",
        "base": "hard",
        "breaks": "9: the nearest insect is the optimal one (every blob the eyes see is an insect)",
        "mechanism": "insect-sized specks float on the surface and drift; the eyes see them as insects",
        "severity": {
            # pieces in the arena: the 3 slots past hard's 5 insects (of its 8); rounded half up in between
            "n_debris": (0, 3),
        },
    },
}

# a ladder tier inherits its base tier's time limit and parameters (so every reader of SCENARIOS[t]["params"]
# and SCENARIOS[t]["max_episode_steps"] sees them), and its severity table starts at the base's values
for _name, _tier in SCENARIOS.items():
    if "base" in _tier:
        _base = SCENARIOS[_tier["base"]]
        if "base" in _base:
            raise ValueError(f"ladder tier {_name!r}: its base {_tier['base']!r} must be a base tier")
        _tier.setdefault("max_episode_steps", _base["max_episode_steps"])
        _tier["params"] = {**_base["params"], **_tier.get("params", {})}
        for _p, (_lo, _hi) in _tier["severity"].items():
            if _p in _tier["params"] and _tier["params"][_p] != _lo:
                raise ValueError(f"ladder tier {_name!r}: {_p} at severity 0 must be the base's value "
                                 f"{_tier['params'][_p]!r}, got {_lo!r}")

LADDER = tuple(name for name, tier in SCENARIOS.items() if "base" in tier)  # the ladder tiers, in order

# Env versions (Gymnasium's rule: a change that alters results bumps the version, the old one stays): each
# version's physics as HuntConfig keywords that its ids pass, every one spelled out so that a later change of
# HuntConfig's defaults leaves each version as it is. v1: RK4 in fixed steps of 0.5 ms; v2: the
# error-controlled ROS34PW2 step (docs/model.md, "Integration"). SCENARIOS[tier]["id"] is the tier's v1 id.
VERSIONS: dict[int, dict] = {1: {"integrator": "rk4", "physics_substeps": 40},
                             2: {"integrator": "rosw", "integrator_tol": 1e-4, "physics_substeps": 40}}
LATEST_VERSION = 2


def env_id(tier: str, version: int = LATEST_VERSION) -> str:
    """The tier's registered id at ``version`` (``env_id("hard")`` -> ``AmphibianHuntHard-v2``)."""
    if tier not in SCENARIOS:
        raise ValueError(f"unknown tier {tier!r}; choose one of {sorted(SCENARIOS)}")
    if version not in VERSIONS:
        raise ValueError(f"unknown env version {version!r}; choose one of {sorted(VERSIONS)}")
    return SCENARIOS[tier]["id"].removesuffix("-v1") + f"-v{version}"


# every registered id -> its tier, in registration order (envs/__init__.py: tier by tier, each version)
TIER_OF: dict[str, str] = {env_id(t, v): t for t in SCENARIOS for v in VERSIONS}


def version_of(id_: str) -> int:
    """The version an id of this project names (``AmphibianHunt-v2`` -> 2)."""
    head, sep, tail = id_.rpartition("-v")
    if not (sep and tail.isdigit() and int(tail) in VERSIONS):
        raise ValueError(f"{id_!r} names no env version of {sorted(VERSIONS)}")
    return int(tail)
BASE_TIERS = tuple(name for name in SCENARIOS if name not in LADDER)


def _lerp(lo, hi, s: float):
    """lo + s (hi - lo), elementwise over pairs; exactly lo at s = 0 and exactly hi at s = 1. A count (both
    ends integers) is rounded half up: (0, 3) gives 2 at severity 0.5."""
    if isinstance(lo, tuple):
        return tuple(_lerp(a, b, s) for a, b in zip(lo, hi, strict=True))
    if s == 1.0:
        return hi
    if isinstance(lo, int) and isinstance(hi, int):
        return int(math.floor(lo + s * (hi - lo) + 0.5))
    return lo + s * (hi - lo)


def check_severity(scenario: str, severity: object) -> float:
    """The ladder tier's severity as a float in [0, 1], or a ValueError naming ``severity``."""
    tier = SCENARIOS[scenario]
    names = ", ".join(tier["severity"])
    ok = isinstance(severity, int | float | np.integer | np.floating) and not isinstance(severity, bool | np.bool_)
    if not (ok and math.isfinite(severity) and 0.0 <= severity <= 1.0):
        raise ValueError(f"severity must be a number in [0, 1] for {tier['id']} (0 = the {tier['base']} tier's "
                         f"world, 1 = the harshest documented setting; it interpolates {names}), got {severity!r}")
    return float(severity)


def tier_params(scenario: str, severity: object = None) -> dict:
    """The tier's parameters (the base tier's, then the severity table's values at ``severity``).

    ``severity`` applies to the ladder tiers only (None: `DEFAULT_SEVERITY`); a base tier takes none."""
    tier = SCENARIOS[scenario]
    if "severity" not in tier:
        if severity is not None:
            raise UnknownParameterError(f"unknown parameter 'severity' for scenario {scenario!r}: only the ladder "
                                        f"tiers {list(LADDER)} take a severity (unexpected keyword argument "
                                        f"'severity')")
        return dict(tier["params"])
    s = check_severity(scenario, DEFAULT_SEVERITY if severity is None else severity)
    return {**tier["params"], **{p: _lerp(lo, hi, s) for p, (lo, hi) in tier["severity"].items()}}

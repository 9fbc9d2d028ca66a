"""Everything that defines one hunting task: world, eyes, creature, control, observation and reward.

`HuntConfig.from_kwargs(scenario, **overrides)` takes one flat namespace: any field of `WorldParams`,
`EyeParams` or `HuntConfig` itself, so ``gymnasium.make("AmphibianHunt-v1", pixel_noise=1.0,
action_mode="velocity")`` works; an unknown name is a ValueError that names it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

from envs.creature import CreatureParams
from envs.creature.params import N_DOF
from envs.world import EyeParams, WorldParams, creature_params_for
from envs.world.params import FLIGHT_SIGMAS, MAX_INSECT_SPEED, _is_int, _is_real

from .errors import UnknownParameterError
from .scenarios import SCENARIOS, tier_params

# actuator limits per coordinate (q1 q2 q3 q5 q6 q7 q8): N, N, N, N m, N, N m, N
TAU_LIMIT = (0.5, 0.5, 0.5, 0.02, 0.05, 0.005, 0.2)
# velocity-mode targets at |action| = 1: m/s, m/s, m/s, rad/s, m/s, rad/s, m/s
VELOCITY_LIMIT = (0.5, 0.5, 0.5, 10.0, 0.5, 10.0, 4.0)

# bounds on the control parameters (docs/env.md, "Arguments")
MIN_CONTROL_DT, MAX_CONTROL_DT = 0.001, 0.1  # s: 1 kHz to 10 Hz (a strike takes about 0.1 s)
# explicit RK4 is stable below 0.8 ms with the muscles' damping (1 ms diverges, docs/model.md); 0.5 ms default
MAX_LAG_FRAMES = 16  # the eyes' latency, in control periods: the state record's ring of past frames
MAX_RK4_STEP = 0.0008  # s, control_dt / physics_substeps
MAX_PHYSICS_SUBSTEPS = 10_000  # 2 us steps at 50 Hz, 25x finer than the 0.05 ms reference; more only costs time
# tau_limit and velocity_limit: at most 100x the frog-sized defaults (at 1000x tau_limit random torques make
# the 0.5 ms steps fail)
MAX_LIMIT_FACTOR = 100.0

MAX_FATIGUE = 100.0  # 1/J: HuntConfig.fatigue, a 10 mJ stamina (one strike's work is of that order)
ACTION_MODES = ("torque", "velocity")
OBS_MODES = ("features", "pixels", "state", "measurements")
REWARD_MODES = ("shaped", "sparse")
# the physics' integrator: "rk4", v1's fixed RK4 steps (physics_substeps of them); "rosw", v2's
# error-controlled ROS34PW2 steps within integrator_tol (docs/model.md, "Integration and joint limits")
INTEGRATORS = ("rk4", "rosw")
MIN_INTEGRATOR_TOL, MAX_INTEGRATOR_TOL = 1e-9, 1e-3  # m: below, steps of ns; above, the 1 mm bar itself


@dataclass(frozen=True)
class HuntConfig:
    world: WorldParams = field(default_factory=WorldParams)
    eye: EyeParams = field(default_factory=EyeParams)
    creature: CreatureParams | None = None  # None: defaults with this world's body limits
    action_mode: str = "torque"
    obs_mode: str = "features"
    reward_mode: str = "shaped"
    control_dt: float = 0.02  # s per env step (50 Hz)
    # RK4 steps per control period, joint-limit contacts located inside them: 40 x 0.5 ms keeps every step
    # of the servo, PPO and random actions within 1 mm of the 0.1 ms reference (docs/model.md)
    physics_substeps: int = 40
    # the integrator: "rk4" (v1's; the -v1 ids) or "rosw" (v2's error-controlled step; the -v2 ids set it),
    # and "rosw"'s error tolerance per integrator step, m at the tip (1e-4 keeps every env step of the servo,
    # PPO, random and bang-bang torques within 0.3 mm of the 0.1 ms reference: docs/model.md); rosw's first
    # step of an episode is control_dt / physics_substeps, the controller's from there on
    integrator: str = "rk4"
    integrator_tol: float = 1e-4
    tau_limit: tuple[float, ...] = TAU_LIMIT
    velocity_limit: tuple[float, ...] = VELOCITY_LIMIT
    velocity_gain: float = 50.0  # 1/s, velocity mode's computed-torque loop
    velocity_substeps: int = 10  # velocity mode: torque recomputed every 2 ms
    strike_threshold: float = 0.02  # m of tongue out that counts as a strike
    # stamina (the ladder's forage tier; 0: tireless): the share of the creature's stamina that one joule of
    # actuator work spends; the episode ends (terminated) when the work done reaches 1 / fatigue
    fatigue: float = 0.0  # 1/J
    # the reward terms, one weight w_<term> each (`REWARD_WEIGHTS`): the info key reward_<term>, the REWARD
    # record's field and the kernel's P.w_<term> all follow from the field; the term's formula is in
    # `envs.hunt.core._step_one`
    w_capture: float = 1.0  # per insect caught
    w_approach: float = 1.0  # per metre of potential gamma*Phi' - Phi, Phi = -distance(tip, nearest insect)
    w_energy: float = 0.1  # per joule of actuator work
    w_miss: float = 0.05  # per strike that catches nothing
    gamma: float = 1.0  # shaping discount: 1 makes the shaped return telescope to Phi(s_T) - Phi(s_0)

    def __post_init__(self) -> None:
        n = "HuntConfig"
        if not isinstance(self.world, WorldParams):
            raise ValueError(f"{n}.world must be a WorldParams, got {self.world!r}")
        if not isinstance(self.eye, EyeParams):
            raise ValueError(f"{n}.eye must be an EyeParams, got {self.eye!r}")
        if self.creature is None:
            object.__setattr__(self, "creature", creature_params_for(self.world))
        if not isinstance(self.creature, CreatureParams):
            raise ValueError(f"{n}.creature must be a CreatureParams, a dict of its fields or None, "
                             f"got {self.creature!r}")
        for name, allowed in (("action_mode", ACTION_MODES), ("obs_mode", OBS_MODES),
                              ("reward_mode", REWARD_MODES), ("integrator", INTEGRATORS)):
            if not (isinstance(getattr(self, name), str) and getattr(self, name) in allowed):
                raise ValueError(f"{n}.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if not (_is_real(self.control_dt) and MIN_CONTROL_DT <= self.control_dt <= MAX_CONTROL_DT):
            raise ValueError(f"{n}.control_dt must be in [{MIN_CONTROL_DT}, {MAX_CONTROL_DT}] s "
                             f"(1 kHz to 10 Hz control), got {self.control_dt!r}")
        for name in ("physics_substeps", "velocity_substeps"):
            v = getattr(self, name)
            if not (_is_int(v) and v >= 1):
                raise ValueError(f"{n}.{name} must be an integer >= 1, got {v!r}")
        if self.physics_substeps > MAX_PHYSICS_SUBSTEPS:
            raise ValueError(f"{n}.physics_substeps must be <= {MAX_PHYSICS_SUBSTEPS}, got {self.physics_substeps!r}")
        if not (_is_real(self.integrator_tol) and MIN_INTEGRATOR_TOL <= self.integrator_tol <= MAX_INTEGRATOR_TOL):
            raise ValueError(f"{n}.integrator_tol must be in [{MIN_INTEGRATOR_TOL:g}, {MAX_INTEGRATOR_TOL:g}] m (the "
                             f"error allowed per integrator step at the tip), got {self.integrator_tol!r}")
        h = self.control_dt / self.physics_substeps
        if self.integrator == "rk4" and h > MAX_RK4_STEP * (1 + 1e-9):
            need = math.ceil(self.control_dt / MAX_RK4_STEP - 1e-9)
            raise ValueError(f"{n}.physics_substeps: the RK4 step control_dt / physics_substeps must be <= "
                             f"{1e3 * MAX_RK4_STEP:g} ms (explicit RK4 diverges on the muscles' 0.3-0.5 ms "
                             f"modes), got {self.control_dt!r} s / {self.physics_substeps!r} = {1e3 * h:g} ms; "
                             f"use physics_substeps >= {need}")
        if self.velocity_substeps > self.physics_substeps:
            raise ValueError(f"{n}.velocity_substeps must be <= physics_substeps = {self.physics_substeps} "
                             f"(the torque is recomputed at most once per RK4 step), got {self.velocity_substeps!r}")
        for name, default, unit in (("tau_limit", TAU_LIMIT, "N or N m"), ("velocity_limit", VELOCITY_LIMIT,
                                                                             "m/s or rad/s")):
            value = getattr(self, name)
            try:
                v = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                v = np.zeros(0)
            top = MAX_LIMIT_FACTOR * np.asarray(default)
            if v.shape != (N_DOF,) or not (np.isfinite(v).all() and (v > 0).all() and (v <= top).all()):
                raise ValueError(
                    f"{n}.{name} needs {N_DOF} numbers, one per coordinate (q1 q2 q3 q5 q6 q7 q8, {unit}), each > 0 "
                    f"and at most {MAX_LIMIT_FACTOR:g}x the default, i.e. <= {tuple(top.tolist())}; a single number "
                    f"is not broadcast (the coordinates' units differ); got {value!r}")
        for name in ("velocity_gain", "strike_threshold", *REWARD_WEIGHTS):
            v = getattr(self, name)
            if not (_is_real(v) and v >= 0):
                raise ValueError(f"{n}.{name} must be a finite number >= 0, got {v!r}")
        loop_dt = self.control_dt / self.velocity_substeps
        if not self.velocity_gain * loop_dt < 2.0:
            raise ValueError(f"{n}.velocity_gain must be < 2 / (control_dt / velocity_substeps) = "
                             f"{2.0 / loop_dt:g} /s (the velocity loop, recomputed every {1e3 * loop_dt:g} ms, "
                             f"is unstable beyond), got {self.velocity_gain!r}")
        if not (_is_real(self.fatigue) and 0 <= self.fatigue <= MAX_FATIGUE):
            raise ValueError(f"{n}.fatigue must be in [0, {MAX_FATIGUE:g}] /J (1 / the joules of work the creature "
                             f"can do in an episode; 0: tireless), got {self.fatigue!r}")
        if not (_is_real(self.gamma) and 0 < self.gamma <= 1):
            raise ValueError(f"{n}.gamma must be in (0, 1], got {self.gamma!r}")
        self._check_world()

    def _check_world(self) -> None:
        """Bounds that tie the world to the creature and the control period."""
        w, e, c, dt = self.world, self.eye, self.creature, self.control_dt
        top_head = w.body_depth[1] + c.a4  # the first tongue joint with the body at the top of its band
        if top_head + e.eye_height >= 0:
            raise ValueError(f"WorldParams.body_depth / EyeParams.eye_height: the eyes must stay under water, "
                             f"but body_depth[1] + a4 + eye_height = {w.body_depth[1]!r} + {c.a4!r} + "
                             f"{e.eye_height!r} = {top_head + e.eye_height:g} m is not < 0")
        reach = top_head + c.q_upper[4] + c.q_upper[6]  # jaw and tongue straight up, both fully out
        if w.insect_height[1] > reach + 1e-12:
            raise ValueError(f"WorldParams.insect_height must be within the tongue's reach: max <= body_depth[1] + "
                             f"a4 + jaw + tongue length = {reach:g} m, got {w.insect_height!r}")
        band = w.insect_height[1] - w.insect_height[0]
        if w.climb_speed * dt > band + 1e-12:  # one bounce per step keeps an insect in its height band
            raise ValueError(
                f"WorldParams.climb_speed and insect_height: climb_speed must be <= (insect_height max - min) / "
                f"control_dt = {band / dt:g} m/s (an insect climbs at most across its height band in one step), "
                f"got climb_speed = {w.climb_speed!r}, insect_height = {w.insect_height!r}")
        box = 2.0 * w.arena_half_width
        if w.boundary == "bounce" and w.speed[1] * dt > box:  # one bounce per step keeps it in the arena
            raise ValueError(
                f"WorldParams.speed and arena_half_width: with boundary='bounce' the speed max must be <= "
                f"2 arena_half_width / control_dt = {box / dt:g} m/s (an insect flies at most across the arena "
                f"in one step), got speed = {w.speed!r}, arena_half_width = {w.arena_half_width!r}")
        if w.prey_kinds and w.top_speed > MAX_INSECT_SPEED:
            raise ValueError(f"WorldParams.large_speed: a large insect's speed, speed max x large_speed = "
                             f"{w.top_speed:g} m/s, must be <= {MAX_INSECT_SPEED:g} m/s, got large_speed = "
                             f"{w.large_speed!r}, speed = {w.speed!r}")
        if w.prey_kinds and w.boundary == "bounce" and w.top_speed * dt > box:
            raise ValueError(f"WorldParams.large_speed: with boundary='bounce', speed max x large_speed must be <= "
                             f"2 arena_half_width / control_dt = {box / dt:g} m/s (one bounce per step), got "
                             f"large_speed = {w.large_speed!r}, speed = {w.speed!r}")
        if w.erratic:  # erratic flight: the same, for a FLIGHT_SIGMAS-sigma velocity
            k = FLIGHT_SIGMAS
            if (w.climb_speed + k * w.flight_sigma_z) * dt > band + 1e-12:
                raise ValueError(
                    f"WorldParams.flight_sigma_z and insect_height: (climb_speed + {k:g} flight_sigma_z) x "
                    f"control_dt must be <= the height band {band:g} m (one bounce per step), got flight_sigma_z"
                    f" = {w.flight_sigma_z!r}, climb_speed = {w.climb_speed!r}, insect_height = {w.insect_height!r}")
            if w.boundary == "bounce" and (w.top_speed + k * w.flight_sigma) * dt > box:
                raise ValueError(
                    f"WorldParams.flight_sigma and arena_half_width: with boundary='bounce', (speed max + {k:g} "
                    f"flight_sigma) x control_dt must be <= 2 arena_half_width = {box:g} m (one bounce per step), "
                    f"got flight_sigma = {w.flight_sigma!r}, speed = {w.speed!r}")
        if w.evasive:  # evasion: the escape velocity (and the flight's spread about it) the same
            k = FLIGHT_SIGMAS if w.erratic else 0.0
            v = w.evade_speed + k * max(w.flight_sigma, w.flight_sigma_z)
            if v * dt > band + 1e-12 or (w.boundary == "bounce" and v * dt > box):
                raise ValueError(
                    f"WorldParams.evade_speed: (evade_speed + {k:g} flight sigma) x control_dt must be <= the height "
                    f"band {band:g} m and (bouncing) 2 arena_half_width = {box:g} m (one bounce per step), got "
                    f"evade_speed = {w.evade_speed!r}")
        if self.lag_frames > MAX_LAG_FRAMES:
            raise ValueError(f"EyeParams.latency must be <= {MAX_LAG_FRAMES} control periods ({MAX_LAG_FRAMES} x "
                             f"control_dt = {MAX_LAG_FRAMES * dt:g} s: the state record keeps that many past frames), "
                             f"got {e.latency!r} s")
        if not self.strike_threshold < c.q_upper[6]:
            raise ValueError(f"HuntConfig.strike_threshold must be below the tongue's full length "
                             f"{c.q_upper[6]:g} m, got {self.strike_threshold!r}")

    @property
    def lag_frames(self) -> int:
        """The eyes' latency in whole control periods (rounded to the nearest; 0: none)."""
        return round(self.eye.latency / self.control_dt)

    @classmethod
    def from_kwargs(cls, scenario: str = "standard", severity: object = None, **overrides: object) -> HuntConfig:
        """The named tier with any of its parameters overridden (flat names, see the module doc); a ladder
        tier at ``severity`` in [0, 1] (`envs.hunt.scenarios.tier_params`), the overrides applied after it."""
        if not (isinstance(scenario, str) and scenario in SCENARIOS):
            raise ValueError(f"unknown scenario {scenario!r}; choose one of {sorted(SCENARIOS)}")
        values = {**tier_params(scenario, severity), **overrides}
        groups: dict[type, dict] = {WorldParams: {}, EyeParams: {}, cls: {}}
        names = {t: {f.name for f in fields(t)} - {"world", "eye"} for t in groups}
        for key, value in values.items():
            owner = next((t for t in groups if key in names[t]), None)
            if owner is None:
                raise UnknownParameterError(f"unknown parameter {key!r} for scenario {scenario!r} "
                                            f"(unexpected keyword argument {key!r})")
            if isinstance(value, list):
                value = tuple(value)
            groups[owner][key] = value
        world = WorldParams(**groups[WorldParams])
        if isinstance(groups[cls].get("creature"), dict):  # a partial override keeps the world's limits
            known = {f.name for f in fields(CreatureParams)}
            unknown = sorted(set(groups[cls]["creature"]) - known)
            if unknown:
                raise ValueError(f"unknown creature parameter {unknown[0]!r}; CreatureParams has {sorted(known)}")
            groups[cls]["creature"] = creature_params_for(world, CreatureParams(**groups[cls]["creature"]))
        return cls(world=world, eye=EyeParams(**groups[EyeParams]), **groups[cls])

    def replace(self, **changes: object) -> HuntConfig:
        return replace(self, **changes)


# the reward terms' weights, in HuntConfig's order: a term is declared by its field w_<term> alone (so no
# other HuntConfig field may start with w_)
REWARD_WEIGHTS = tuple(f.name for f in fields(HuntConfig) if f.name.startswith("w_"))

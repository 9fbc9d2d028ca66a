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
from envs.world import EyeParams, WorldParams, creature_params_for

from .scenarios import SCENARIOS

# actuator limits per coordinate (q1 q2 q3 q5 q6 q7 q8): N, N, N, N m, N, N m, N
TAU_LIMIT = (0.5, 0.5, 0.5, 0.02, 0.05, 0.005, 0.2)
# velocity-mode targets at |action| = 1: m/s, m/s, m/s, rad/s, m/s, rad/s, m/s
VELOCITY_LIMIT = (0.5, 0.5, 0.5, 10.0, 0.5, 10.0, 4.0)

class UnknownParameterError(TypeError, ValueError):
    """An unknown keyword: a ValueError naming it, and the TypeError Python raises for unexpected keywords
    (what libraries such as TorchRL probe for when they try optional arguments like ``frameskip``)."""


ACTION_MODES = ("torque", "velocity")
OBS_MODES = ("features", "pixels", "state")
REWARD_MODES = ("shaped", "sparse")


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
    tau_limit: tuple[float, ...] = TAU_LIMIT
    velocity_limit: tuple[float, ...] = VELOCITY_LIMIT
    velocity_gain: float = 50.0  # 1/s, velocity mode's computed-torque loop
    velocity_substeps: int = 10  # velocity mode: torque recomputed every 2 ms
    strike_threshold: float = 0.02  # m of tongue out that counts as a strike
    w_capture: float = 1.0  # per insect caught
    w_approach: float = 1.0  # per metre of potential gamma*Phi' - Phi, Phi = -distance(tip, nearest insect)
    w_energy: float = 0.1  # per joule of actuator work
    w_miss: float = 0.05  # per strike that catches nothing
    gamma: float = 1.0  # shaping discount: 1 makes the shaped return telescope to Phi(s_T) - Phi(s_0)

    def __post_init__(self) -> None:
        n = "HuntConfig"
        if self.creature is None:
            object.__setattr__(self, "creature", creature_params_for(self.world))
        for name, allowed in (("action_mode", ACTION_MODES), ("obs_mode", OBS_MODES),
                              ("reward_mode", REWARD_MODES)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{n}.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if not (math.isfinite(self.control_dt) and self.control_dt > 0):
            raise ValueError(f"{n}.control_dt must be > 0 s, got {self.control_dt!r}")
        for name in ("physics_substeps", "velocity_substeps"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"{n}.{name} must be an integer >= 1, got {v!r}")
        for name in ("tau_limit", "velocity_limit"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (7,) or not (np.isfinite(v).all() and (v > 0).all()):
                raise ValueError(f"{n}.{name} needs 7 positive numbers, got {getattr(self, name)!r}")
        for name in ("velocity_gain", "strike_threshold", "w_capture", "w_approach", "w_energy", "w_miss"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{n}.{name} must be >= 0, got {v!r}")
        if not (0 < self.gamma <= 1):
            raise ValueError(f"{n}.gamma must be in (0, 1], got {self.gamma!r}")

    @classmethod
    def from_kwargs(cls, scenario: str = "standard", **overrides: object) -> HuntConfig:
        """The named tier with any of its parameters overridden (flat names, see the module doc)."""
        if scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {scenario!r}; choose one of {sorted(SCENARIOS)}")
        values = {**SCENARIOS[scenario]["params"], **overrides}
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
            groups[cls]["creature"] = creature_params_for(world, CreatureParams(**groups[cls]["creature"]))
        return cls(world=world, eye=EyeParams(**groups[EyeParams]), **groups[cls])

    def replace(self, **changes: object) -> HuntConfig:
        return replace(self, **changes)

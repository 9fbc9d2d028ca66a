"""`HuntingEnv`: the amphibious hunter as a gymnasium environment. Documentation: docs/env.md."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from .batch import HuntBatch
from .config import HuntConfig
from .layout import N_DOF


class HuntingEnv(gym.Env):
    """An amphibious creature under water hunts insects above it with its tongue.

    ## Description
    The seed report's creature (7 coordinates: body heave/surge/sway, jaw pitch/extension, tongue
    pitch/length; Lagrange-Euler dynamics with buoyancy and drag) sees insects through two upward-looking
    eyes, through the refracting water surface. Catch every insect with the sticky tongue tip.

    ## Action Space
    ``Box(-1, 1, (7,))``. ``action_mode="torque"``: generalized forces, times the actuator limits
    ``tau_limit`` (N or N m). ``"velocity"``: joint-velocity targets, times ``velocity_limit``, tracked by
    a computed-torque loop tau = D(q) K_v (qd* - qd) + C qd + g - Q_water (buoyancy and drag), clipped to
    ``tau_limit``. Out-of-bound
    actions are clipped; NaN/inf or a wrong shape raise ValueError.

    ## Observation Space
    ``obs_mode="features"`` (default): ``Box(-1, 1, (9K + 16,))``, K = ``max_insects`` slots nearest first
    (by stereo range, constant refraction correction), then the proprioception:

    | Num | Observation | Min | Max | Unit |
    |-----|-------------|-----|-----|------|
    | 9k + 0..3 | slot k: uL, vL, uR, vR, (u - c) / c, c = resolution / 2 | -1 | 1 | half image widths |
    | 9k + 4..7 | slot k: their optical flows, clipped | -1 | 1 | image widths / s |
    | 9k + 8 | slot k: visible in both eyes (0: the slot is all zeros) | 0 | 1 | flag |
    | 9K + 0..6 | q, its joint limits mapped to -1, 1 | -1 | 1 | |
    | 9K + 7..13 | qd / ``velocity_limit``, clipped | -1 | 1 | |
    | 9K + 14, 15 | strike active, strike caught | 0 | 1 | flags |

    ``"measurements"``: ``Box(-1, 1, (18K + 16,))``, what the eyes measure and nothing more: 3 frames
    (h = 0 the current one, 1 and 2 the control periods before; zeros before the episode's first), each the
    left eye's K slots then the right eye's (e = 0, 1), each one detection of that eye (alive, in front of
    it, inside its image, whatever the other eye sees), in image order (u, then v, ascending), the empty
    slots last and all zeros; then the same 16 proprioceptive values:

    | Num | Observation | Min | Max | Unit |
    |-----|-------------|-----|-----|------|
    | 6Kh + 3Ke + 3i + 0, 1 | frame h, eye e, detection i: u, v, (u - c) / c | -1 | 1 | half image widths |
    | 6Kh + 3Ke + 3i + 2 | frame h, eye e, slot i holds a detection | 0 | 1 | flag |
    | 18K + 0..15 | q, qd, strike active, strike caught, as in features | -1 | 1 | |

    No range order, no identities, no flow, no stereo pairing: which detection is which insect is the
    agent's problem (``features`` carries the constant refraction correction's range order, flow and
    stereo pairs from true identities, and both-eye visibility: docs/env.md, Observation Space).
    ``"pixels"``: Dict(eyes: (2, S, S) uint8, proprio: the last 16 values). ``"state"``: true insect
    positions/velocities (normalized, nearest first) + proprio, for upper bounds.

    ## Rewards
    +``w_capture`` x the value of each insect caught (1; a large prey's ``large_value`` in the forage
    tier); shaping (``reward_mode="shaped"``): ``w_approach`` (gamma Phi' - Phi)
    with Phi = -distance(tip, nearest live insect) in m and gamma = 1 by default, -``w_energy`` x actuator
    work (J), and -``w_miss`` per strike (tongue out past ``strike_threshold`` and back) that caught nothing.
    ``"sparse"``: captures only. Each term is in ``info``, with captures, insects_spawned, insects_left,
    is_success, energy (J), value_caught, value_spawned (the insects' values: their counts without prey
    kinds), exhausted (the stamina, ``fatigue``, spent) and debris_taken (floating specks the tongue took).

    ## Starting State
    Body at a uniform position over the arena, uniform depth in the band, jaw and tongue in and pointing
    up, at rest. Insects uniform in the arena and height band (see `envs.world`).

    ## Episode End
    Terminated when no insect is left (all caught, or lost out of the arena) or, with ``fatigue`` > 0, when
    the actuators' work reaches 1 / ``fatigue`` J (the forage tier's stamina); truncated by the registered
    time limit (easy 500, standard 1000, hard 1500 steps of 0.02 s).

    ## Arguments
    ``scenario`` ("easy", "standard", "hard"), ``render_mode`` ("rgb_array", "human"), and any parameter
    of `HuntConfig`, `WorldParams` or `EyeParams` by name. A range (``n_insects``, ``speed``,
    ``insect_height``) takes a (min, max) pair or one number x for the fixed range (x, x). Every value is
    checked against a physical bound at construction (docs/env.md); a bad one is a ValueError naming it.
    A ladder tier takes ``severity`` in [0, 1], or ``severity_levels``, a list of them: each episode then
    draws its severity from the list (`envs.hunt.levels`; ``info["severity"]``).
    ``reset(seed=...)`` takes no ``options`` (None or an empty dict; any key is a ValueError);
    ``step()`` before the first ``reset()`` raises gymnasium's ResetNeeded.

    ## Version History
    * v1: converged physics (40 RK4 substeps of 0.5 ms, joint-limit contacts located inside them,
      captures on the integrated tip path), muscle joint damping, one consistent water model
      (docs/model.md). Every v0 result is void. Added within v1, changing no existing result:
      ``obs_mode="measurements"``.
    * v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}

    def __init__(self, scenario: str = "standard", render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        levels = kwargs.pop("severity_levels", None)
        if levels is not None:  # each episode at a severity drawn from these (`envs.hunt.levels`)
            from .levels import SeverityLevels

            self._batch = SeverityLevels(scenario, 1, levels, **kwargs)
            self.config = self._batch.config
        else:
            self.config = HuntConfig.from_kwargs(scenario, **kwargs)
            self._batch = HuntBatch(self.config, 1)
        self.scenario = scenario
        self.render_mode = render_mode
        self.observation_space = self._batch.observation_space()
        self.action_space = self._batch.action_space()
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.config.control_dt))}
        self._viewer = None
        self._action = np.zeros((1, N_DOF))
        self._rngs: list[np.random.Generator] = []

    @property
    def state(self) -> np.void:
        """The env's full state record (q, qd, insects, ...), for debugging and oracles."""
        return self._batch.S[0]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode drawn from ``seed`` (or the env's running Generator). The env takes no reset
        ``options``: None or an empty dict; any key is a ValueError (the tier and its overrides are set at
        construction)."""
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options must be a dict or None, got {options!r}")
        if options:
            raise ValueError(f"HuntingEnv.reset takes no options (set parameters at construction: "
                             f"gym.make(id, **overrides)), got unknown option keys {sorted(map(str, options))}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0):
            raise ValueError(f"seed must be None or an integer >= 0, got {seed!r}")
        super().reset(seed=seed)
        self._rngs = [self.np_random]
        self._batch.reset([0], self._rngs)
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._info()

    def step(self, action):
        if not self._rngs:
            raise gym.error.ResetNeeded("call reset() before step()")
        try:
            action = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"action must be {N_DOF} numbers, got {action!r}: {exc}") from None
        if action.shape != (N_DOF,):
            raise ValueError(f"action must have shape ({N_DOF},), got {action.shape}")
        self._action[0] = action
        self._batch.step(self._action, self._rngs)
        reward, terminated, info = self._batch.result_one(0)
        if self.render_mode == "human":
            self.render()
        return self._obs(), reward, terminated, False, info

    def _obs(self):
        if self.config.obs_mode != "pixels" and isinstance(self._batch, HuntBatch):
            return self._batch.obs[0].copy()
        obs = self._batch.observations(slice(0, 1))
        return {k: v[0] for k, v in obs.items()} if isinstance(obs, dict) else obs[0].copy()

    def _info(self) -> dict[str, Any]:
        return self._batch.info_one(0)

    def render(self):
        from .render_scene import SceneViewer, render_frame

        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        batch = self._batch
        if not isinstance(batch, HuntBatch):  # severity_levels: the world of this episode's level
            batch = batch.batches[int(batch.level[0])]
        frame = render_frame(batch, 0)
        if self.render_mode == "rgb_array":
            return frame
        if self._viewer is None:
            self._viewer = SceneViewer(frame.shape[1], frame.shape[0], self.metadata["render_fps"])
        self._viewer.show(frame)
        return None

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

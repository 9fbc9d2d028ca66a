"""`HuntingVectorEnv`: N hunts in one fused numba step (gymnasium's ``vector_entry_point``).

It reproduces a `gymnasium.vector.SyncVectorEnv` of N `HuntingEnv` (each under its registered TimeLimit)
step for step: the same per-env seeding (seed + i), the same draws in the same order, and gymnasium 1.x's
next-step autoreset (the step after an episode ends resets that env, returning reward 0). ``SAME_STEP``
autoreset is available too (the SB3 adapter uses it); final observations then come in
``info["final_obs"]`` / ``info["final_info"]``. With ``DISABLED`` an env whose episode ended is left as it
ended until ``reset(options={"reset_mask": ...})`` starts it anew: later steps do not step it (its
observation stays its last, its reward is 0, terminated and truncated False), where SyncVectorEnv asserts
that the caller reset it. An evaluation that wants each env's first episode steps only the envs still in
theirs.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .batch import HuntBatch
from .config import HuntConfig
from .layout import N_DOF

# the most envs one vector env holds: 16x the 4096 the kernels are measured at, a few GB of state records
# (the pixels mode's 64x64 eye images, 32 KB an env, are the largest); past it, a named error, not a MemoryError
MAX_NUM_ENVS = 65536


class HuntingVectorEnv(VectorEnv):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scenario: str = "standard", max_episode_steps: int | None = None,
                 render_mode: str | None = None, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **kwargs: Any) -> None:
        if not (isinstance(num_envs, int) and 1 <= num_envs <= MAX_NUM_ENVS):
            raise ValueError(f"num_envs must be an integer in [1, {MAX_NUM_ENVS}], got {num_envs!r}")
        if max_episode_steps is not None and not (isinstance(max_episode_steps, int) and max_episode_steps >= 1):
            raise ValueError(f"max_episode_steps must be an integer >= 1, got {max_episode_steps!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be one of {[m.value for m in AutoresetMode]}, got "
                             f"{autoreset_mode!r}") from None
        levels = kwargs.pop("severity_levels", None)
        if levels is not None:  # each episode at a severity drawn from these (`envs.hunt.levels`)
            from .levels import SeverityLevels

            self._batch = SeverityLevels(scenario, num_envs, levels, **kwargs)
            self.config = self._batch.config
        else:
            self.config = HuntConfig.from_kwargs(scenario, **kwargs)
            self._batch = HuntBatch(self.config, num_envs)
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.render_mode = render_mode
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode,
                         "render_fps": int(round(1.0 / self.config.control_dt))}
        self.single_observation_space = self._batch.observation_space()
        self.single_action_space = self._batch.action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._rngs = [seeding.np_random(None)[0] for _ in range(num_envs)]
        self._autoreset = np.zeros(num_envs, dtype=bool)  # ended: reset next step (NEXT_STEP) or left (DISABLED)
        self._was_reset = np.zeros(num_envs, dtype=bool)  # step() needs every env reset once

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list needs {self.num_envs} entries, got {len(seeds)}")
        bad = [s for s in seeds if s is not None and (isinstance(s, bool) or not isinstance(s, int | np.integer)
                                                      or s < 0)]
        if bad:
            raise ValueError(f"seed must be None, an integer >= 0 or a list of them, got {bad[0]!r}")
        mask = np.ones(self.num_envs, dtype=bool)
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"options must be a dict or None, got {options!r}")
        unknown = sorted(map(str, set(options or ()) - {"reset_mask"}))
        if unknown:
            raise ValueError(f"HuntingVectorEnv.reset takes only the option 'reset_mask', got unknown option "
                             f"keys {unknown}")
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
            if mask.shape != (self.num_envs,) or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) "
                                 "with at least one True")
        idx = np.flatnonzero(mask)
        for i in idx:  # like gymnasium.Env.reset: a None seed keeps the env's Generator going
            if seeds[i] is not None:
                self._rngs[i] = seeding.np_random(seeds[i])[0]
        self._batch.reset(idx, [self._rngs[i] for i in idx])
        self._autoreset[idx] = False
        self._was_reset[idx] = True
        return self._batch.observations(), self._info(idx)

    def step(self, actions):
        try:
            actions = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"actions must be ({self.num_envs}, {N_DOF}) numbers: {exc}") from None
        if actions.shape != (self.num_envs, N_DOF):
            raise ValueError(f"actions must have shape ({self.num_envs}, {N_DOF}), got {actions.shape}")
        if not self._was_reset.all():
            raise gym.error.ResetNeeded(f"call reset() before step() (envs {np.flatnonzero(~self._was_reset).tolist()} "
                                        "were never reset)")
        reset_now = self._autoreset.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else None
        if self.autoreset_mode == AutoresetMode.SAME_STEP:
            active = np.ones(self.num_envs, dtype=bool)
        else:  # NEXT_STEP: the ended envs are reset below instead; DISABLED: they are left as they ended
            active = ~self._autoreset
        if active.any():
            self._batch.step(actions, self._rngs, active)
        terminated = self._batch.terminated() & active
        t = self._batch.S["t"]
        truncated = (t >= self.max_episode_steps) & active if self.max_episode_steps else np.zeros_like(active)
        reward = np.where(active, self._batch.S["reward"], 0.0)
        done = terminated | truncated
        every = np.arange(self.num_envs)
        if reset_now is not None:  # next step: this step's resets first, then one info of the new state
            if reset_now.any():
                idx = np.flatnonzero(reset_now)
                self._batch.reset(idx, [self._rngs[i] for i in idx])
            self._autoreset = done
            info = self._info(every)
        elif self.autoreset_mode == AutoresetMode.DISABLED:
            self._autoreset |= done
            info = self._info(every)
        else:  # same step: report the final observation and info, then reset
            info = self._info(every)
            if done.any():
                idx = np.flatnonzero(done)
                final_obs = self._batch.observations()
                self._batch.reset(idx, [self._rngs[i] for i in idx])
                final_info, info = info, self._info(every)
                if isinstance(final_obs, dict):
                    info["final_obs"] = final_obs
                else:  # like SyncVectorEnv: an object array holding each finished env's observation
                    info["final_obs"] = np.empty(self.num_envs, dtype=object)
                    for i in idx:
                        info["final_obs"][i] = final_obs[i]
                info["_final_obs"] = done
                info["final_info"] = final_info
                info["_final_info"] = done
        obs = self._batch.observations()
        return obs, reward, terminated, truncated, info

    def _info(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        info = self._batch.infos()
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[idx] = True
        out: dict[str, np.ndarray] = {}
        for k, v in info.items():
            out[k] = np.where(mask, v, np.zeros_like(v))
            out[f"_{k}"] = mask.copy()
        return out

    def render(self):
        if self.render_mode != "rgb_array":
            gym.logger.warn("render() needs render_mode='rgb_array'")
            return None
        if not isinstance(self._batch, HuntBatch):
            raise ValueError("render() draws one severity's world: make the env with severity=, not severity_levels=")
        from .render_scene import render_frame

        return tuple(render_frame(self._batch, b) for b in range(self.num_envs))

"""`HuntSB3VecEnv`: Stable-Baselines3's VecEnv interface over the native vector env.

SB3 resets finished envs within the same step and wants the last observation in
``infos[i]["terminal_observation"]`` and time-limit truncation in ``infos[i]["TimeLimit.truncated"]``; so
this adapter runs `HuntingVectorEnv` in gymnasium's SAME_STEP autoreset mode and translates.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from .vector import HuntingVectorEnv


class HuntSB3VecEnv(VecEnv):
    """``render_mode="rgb_array"`` renders every env (`get_images`), so SB3's ``render()`` tiles them and
    ``VecVideoRecorder`` records them (at the env's ``render_fps``)."""

    def __init__(self, num_envs: int, scenario: str = "standard", max_episode_steps: int | None = None,
                 seed: int | None = None, render_mode: str | None = None, **kwargs: Any) -> None:
        if max_episode_steps is None:
            from .scenarios import SCENARIOS

            max_episode_steps = SCENARIOS[scenario]["max_episode_steps"] if scenario in SCENARIOS else None
        self.venv = HuntingVectorEnv(num_envs, scenario=scenario, max_episode_steps=max_episode_steps,
                                     render_mode=render_mode, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self.metadata = {**self.metadata, "render_fps": self.venv.metadata["render_fps"]}
        self._seed = seed
        self._actions: np.ndarray | None = None

    def reset(self):
        obs, _ = self.venv.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = []
        keys = [k for k in info if not k.startswith("_") and k not in ("final_obs", "final_info")]
        final = info.get("final_info")
        for i in range(self.num_envs):
            src = final if (dones[i] and final is not None) else info
            d = {k: src[k][i].item() if hasattr(src[k][i], "item") else src[k][i] for k in keys}
            if dones[i]:
                fo = info["final_obs"]
                d["terminal_observation"] = {k: v[i] for k, v in fo.items()} if isinstance(fo, dict) else fo[i]
                d["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                d["episode_done"] = True
            infos.append(d)
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """Each env's rgb frame (480 x 360, the single env's rendering); None each without rgb_array."""
        if self.render_mode != "rgb_array":
            warnings.warn(f"get_images() needs render_mode='rgb_array', not {self.render_mode!r}: "
                          "pass render_mode='rgb_array' to HuntSB3VecEnv", stacklevel=2)
            return [None] * self.num_envs
        return list(self.venv.render())

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        self._seed = seed
        return [None if seed is None else seed + i for i in range(self.num_envs)]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.venv, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(self.venv, method_name)(*method_args, **method_kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

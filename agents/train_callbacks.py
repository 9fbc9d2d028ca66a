"""Training callbacks and checkpoint helpers for train.py.

TensorBoard tags follow CleanRL's groups: SB3 writes ``rollout/``, ``train/`` and ``eval/``; this module adds
``charts/capture_rate`` (caught / spawned per finished episode), ``charts/time_to_capture_s`` (first capture)
and ``charts/energy_j`` (actuator work per episode), averaged over the episodes since the last dump.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

CONTROL_DT = 0.02


def episode_capture_rate(ep: dict) -> float:
    """Caught / spawned insects of one finished episode's VecMonitor info."""
    return float(ep.get("captures", 0)) / max(float(ep.get("insects_spawned", 0)), 1.0)


class HuntMetricsCallback(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self._rates: list[float] = []
        self._ttc: list[float] = []
        self._energy: list[float] = []

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            ep = info.get("episode")
            if ep is None:
                continue
            self._rates.append(episode_capture_rate(ep))
            first = float(ep.get("first_capture_step", -1))
            if first >= 0:
                self._ttc.append(first * CONTROL_DT)
            self._energy.append(float(ep.get("energy", 0.0)))
        if self._rates:
            self.logger.record("charts/capture_rate", float(np.mean(self._rates)))
            self.logger.record("charts/energy_j", float(np.mean(self._energy)))
            if self._ttc:
                self.logger.record("charts/time_to_capture_s", float(np.mean(self._ttc)))
        return True

    def _on_rollout_end(self) -> None:
        self._rates, self._ttc, self._energy = [], [], []


def checkpoint_paths(ckpt: Path) -> tuple[Path | None, Path | None]:
    """The VecNormalize statistics and replay buffer saved with an SB3 checkpoint (CheckpointCallback names)."""
    stem = ckpt.stem  # rl_model_12345_steps
    prefix, _, rest = stem.rpartition("_")  # rest == "steps"
    base, _, steps = prefix.rpartition("_")
    stats = ckpt.with_name(f"{base}_vecnormalize_{steps}_steps.pkl")
    buffer = ckpt.with_name(f"{base}_replay_buffer_{steps}_steps.pkl")
    return (stats if stats.is_file() else None), (buffer if buffer.is_file() else None)


def save_checkpoint(model: BaseAlgorithm, folder: Path, prefix: str = "rl_model") -> Path:
    """Save model, VecNormalize statistics and (SAC) replay buffer under CheckpointCallback's names.

    Atomic per checkpoint: every file is written under a temporary name and renamed, the model zip last, so a
    process killed mid-save leaves no zip (and a zip on disk always has its statistics and buffer beside it).
    """
    folder = Path(folder)
    tmp = folder / ".partial"
    tmp.mkdir(parents=True, exist_ok=True)
    steps = model.num_timesteps
    env = model.get_env()
    if hasattr(model, "save_replay_buffer") and getattr(model, "replay_buffer", None) is not None:
        name = f"{prefix}_replay_buffer_{steps}_steps.pkl"
        model.save_replay_buffer(str(tmp / name))
        os.replace(tmp / name, folder / name)
    if env is not None and hasattr(env, "obs_rms"):
        name = f"{prefix}_vecnormalize_{steps}_steps.pkl"
        env.save(str(tmp / name))
        os.replace(tmp / name, folder / name)
    name = f"{prefix}_{steps}_steps.zip"
    model.save(str(tmp / name))
    os.replace(tmp / name, folder / name)
    return folder / name


class CheckpointEvery(BaseCallback):
    """Atomic checkpoints (save_checkpoint) every ``every`` env steps, counted over all envs."""

    def __init__(self, every: int, folder: Path) -> None:
        super().__init__()
        self.every, self.folder, self.last = every, Path(folder), 0

    def _init_callback(self) -> None:
        self.last = self.num_timesteps  # a resumed run counts from where it stopped

    def _on_step(self) -> bool:
        if self.num_timesteps - self.last >= self.every:
            self.last = self.num_timesteps
            save_checkpoint(self.model, self.folder)
        return True

"""Training callbacks and checkpoint helpers for train.py.

TensorBoard tags follow CleanRL's groups: SB3 writes ``rollout/``, ``train/`` and ``eval/``; this module adds
``charts/capture_rate`` (caught / spawned per finished episode), ``charts/time_to_capture_s`` (first capture)
and ``charts/energy_j`` (actuator work per episode), averaged over the episodes since the last dump.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

CONTROL_DT = 0.02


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
            spawned = max(float(ep.get("insects_spawned", 0)), 1.0)
            self._rates.append(float(ep.get("captures", 0)) / spawned)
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
    """Save model, VecNormalize statistics and (SAC) replay buffer under CheckpointCallback's names."""
    folder.mkdir(parents=True, exist_ok=True)
    steps = model.num_timesteps
    path = folder / f"{prefix}_{steps}_steps.zip"
    model.save(str(path))
    env = model.get_env()
    if env is not None and hasattr(env, "obs_rms"):
        env.save(str(folder / f"{prefix}_vecnormalize_{steps}_steps.pkl"))
    if hasattr(model, "save_replay_buffer") and getattr(model, "replay_buffer", None) is not None:
        model.save_replay_buffer(str(folder / f"{prefix}_replay_buffer_{steps}_steps.pkl"))
    return path

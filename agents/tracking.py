"""Constant-velocity Kalman tracking of insects from stereo points, batched over envs.

Each env keeps up to M tracks, state (x, y, z, vx, vy, vz) in world metres. Every frame: predict, associate
each measured point to the nearest predicted track inside a gate (greedy, nearest pairs first), update,
start tracks for the unmatched points, and drop tracks not seen for `max_misses` frames (caught, or gone).
"""

from __future__ import annotations

import numpy as np


class InsectTracker:
    def __init__(self, n_envs: int, max_tracks: int, dt: float, accel_noise: float = 0.5,
                 gate: float = 0.04, max_misses: int = 5) -> None:
        if dt <= 0:
            raise ValueError(f"dt must be > 0 s, got {dt!r}")
        self.B, self.M, self.dt = n_envs, max_tracks, dt
        self.gate, self.max_misses = gate, max_misses
        self.x = np.zeros((n_envs, max_tracks, 6))
        self.P = np.zeros((n_envs, max_tracks, 6, 6))
        self.active = np.zeros((n_envs, max_tracks), dtype=bool)
        self.misses = np.zeros((n_envs, max_tracks), dtype=int)
        self.hits = np.zeros((n_envs, max_tracks), dtype=int)
        self.matched = np.full((n_envs, max_tracks), -1)  # measurement index that updated each track
        F = np.eye(6)
        F[:3, 3:] = dt * np.eye(3)
        self.F = F
        q = accel_noise**2
        G = np.vstack([0.5 * dt**2 * np.eye(3), dt * np.eye(3)])
        self.Q = q * G @ G.T
        self.H = np.hstack([np.eye(3), np.zeros((3, 3))])

    def reset(self, mask: np.ndarray | None = None) -> None:
        mask = np.ones(self.B, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        self.active[mask] = False
        self.misses[mask] = 0
        self.hits[mask] = 0

    def predict(self) -> None:
        self.x = self.x @ self.F.T
        self.P = self.F @ self.P @ self.F.T + self.Q

    def update(self, points: np.ndarray, valid: np.ndarray, sigma: np.ndarray) -> None:
        """points (B, K, 3), valid (B, K), sigma (B, K, 3): measurement std per axis (m)."""
        B, K = valid.shape
        pred = self.x[..., :3]  # (B, M, 3)
        d = np.linalg.norm(points[:, :, None, :] - pred[:, None, :, :], axis=-1)  # (B, K, M)
        d = np.where(valid[:, :, None] & self.active[:, None, :], d, np.inf)
        gate = self.gate + 3.0 * np.sqrt(np.maximum(np.einsum("bmii->bmi", self.P[..., :3, :3]).max(-1), 0))
        d = np.where(d <= gate[:, None, :], d, np.inf)
        matched_meas = np.zeros((B, K), dtype=bool)
        matched_track = np.zeros((B, self.M), dtype=bool)
        self.matched[:] = -1
        for _ in range(min(K, self.M)):  # greedy: nearest remaining pair in each env
            flat = d.reshape(B, -1)
            best = flat.argmin(axis=1)
            ok = np.isfinite(flat[np.arange(B), best])
            if not ok.any():
                break
            k, m = np.divmod(best, self.M)
            b = np.flatnonzero(ok)
            k, m = k[ok], m[ok]
            self._kalman(b, m, points[b, k], sigma[b, k])
            matched_meas[b, k] = True
            matched_track[b, m] = True
            self.matched[b, m] = k
            d[b, k, :] = np.inf
            d[b, :, m] = np.inf
        self.misses = np.where(self.active & ~matched_track, self.misses + 1, 0)
        self.active &= self.misses <= self.max_misses
        # new tracks for the points nobody claimed
        for b, k in zip(*np.nonzero(valid & ~matched_meas), strict=True):
            free = np.flatnonzero(~self.active[b])
            if len(free) == 0:
                continue
            m = free[0]
            self.x[b, m] = np.concatenate([points[b, k], np.zeros(3)])
            self.P[b, m] = np.diag(np.concatenate([sigma[b, k] ** 2, np.full(3, 0.1**2)]))
            self.active[b, m] = True
            self.misses[b, m] = 0
            self.hits[b, m] = 1
            self.matched[b, m] = k

    def _kalman(self, b: np.ndarray, m: np.ndarray, z: np.ndarray, sigma: np.ndarray) -> None:
        x, P, H = self.x[b, m], self.P[b, m], self.H
        R = np.einsum("ni,ij->nij", sigma**2, np.eye(3))
        S = H @ P @ H.T + R
        Kg = P @ H.T @ np.linalg.inv(S)
        self.x[b, m] = x + np.einsum("nij,nj->ni", Kg, z - x[:, :3])
        self.P[b, m] = (np.eye(6) - Kg @ H) @ P
        self.hits[b, m] += 1

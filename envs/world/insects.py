"""Insects: seeded spawning, constant-velocity flight, walls, and capture by the tongue tip.

State is a batch of K slots per env: ``pos`` (B, K, 3) m, ``vel`` (B, K, 3) m/s, ``alive`` (B, K). Every
random draw comes from the numpy Generator passed in; the draw count does not depend on how many insects an
env gets, so one seed always gives the same insects.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .params import WorldParams


class InsectState(NamedTuple):
    pos: np.ndarray  # (B, K, 3) m
    vel: np.ndarray  # (B, K, 3) m/s
    alive: np.ndarray  # (B, K) bool: in the arena and not yet caught
    n_spawned: np.ndarray  # (B,) int


def spawn(rng: np.random.Generator, world: WorldParams, batch: int) -> InsectState:
    """N insects per env, N uniform in ``world.n_insects``, uniform in the arena box and height band."""
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    if not (isinstance(batch, int | np.integer) and batch >= 1):
        raise ValueError(f"batch must be an integer >= 1, got {batch!r}")
    K, a = world.max_insects, world.arena_half_width
    lo, hi = world.n_insects
    n = rng.integers(lo, hi + 1, size=batch)
    xy = rng.uniform(-a, a, size=(batch, K, 2))
    z = rng.uniform(*world.insect_height, size=(batch, K, 1))
    speed = rng.uniform(*world.speed, size=(batch, K))
    heading = rng.uniform(0.0, 2 * np.pi, size=(batch, K))
    climb = rng.uniform(-world.climb_speed, world.climb_speed, size=(batch, K))
    alive = np.arange(K)[None, :] < n[:, None]
    pos = np.concatenate([xy, z], axis=-1) * alive[..., None]
    vel = np.stack([speed * np.cos(heading), speed * np.sin(heading), climb], axis=-1) * alive[..., None]
    return InsectState(pos, vel, alive, n)


def _reflect(p: np.ndarray, v: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    over, under = p > hi, p < lo
    p = np.where(over, 2 * hi - p, np.where(under, 2 * lo - p, p))
    v = np.where(over | under, -v, v)
    return p, v


def move(state: InsectState, dt: float, world: WorldParams) -> tuple[InsectState, np.ndarray]:
    """Fly every live insect for ``dt`` s. Returns the new state and the insects lost this step (B, K).

    Insects bounce between the height band's limits; at the arena walls they bounce or, with
    ``boundary="leave"``, leave and are lost.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be > 0 s, got {dt!r}")
    live = state.alive[..., None]
    pos = np.where(live, state.pos + state.vel * dt, state.pos)
    vel = state.vel.copy()
    z, vz = _reflect(pos[..., 2], vel[..., 2], *world.insect_height)
    pos[..., 2], vel[..., 2] = z, vz
    a = world.arena_half_width
    lost = np.zeros_like(state.alive)
    if world.boundary == "bounce":
        for axis in (0, 1):
            pos[..., axis], vel[..., axis] = _reflect(pos[..., axis], vel[..., axis], -a, a)
    else:
        lost = state.alive & (np.abs(pos[..., :2]) > a).any(axis=-1)
    pos = np.where(live, pos, state.pos)
    vel = np.where(live, vel, state.vel)
    return InsectState(pos, vel, state.alive & ~lost, state.n_spawned), lost


def closest_approach(state: InsectState, tip_from: np.ndarray, tip_to: np.ndarray, dt: float) -> np.ndarray:
    """Smallest tip-insect distance (B, K) during a step in which both move in straight lines.

    The tip goes from ``tip_from`` to ``tip_to`` (B, 3) while each insect flies at its velocity; checking
    the whole segment means a fast strike cannot pass through an insect between two samples.
    """
    r0 = state.pos - state.vel * dt - tip_from[:, None, :]  # insect relative to tip, start of step
    dr = state.vel * dt - (tip_to - tip_from)[:, None, :]
    denom = np.einsum("bki,bki->bk", dr, dr)
    s = np.where(denom > 0, -np.einsum("bki,bki->bk", r0, dr) / np.where(denom > 0, denom, 1.0), 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.linalg.norm(r0 + s[..., None] * dr, axis=-1)


def capture(state: InsectState, tip_from: np.ndarray, tip_to: np.ndarray, dt: float,
            world: WorldParams) -> tuple[InsectState, np.ndarray]:
    """Remove the live insects that the tip touched during the step (sticky tip, assumption 4).

    Call after `move` for the same step. Returns the new state and the insects caught (B, K).
    """
    tip_from, tip_to = np.asarray(tip_from, float), np.asarray(tip_to, float)
    if tip_from.shape != (state.pos.shape[0], 3) or tip_to.shape != tip_from.shape:
        raise ValueError(f"tip_from and tip_to must have shape ({state.pos.shape[0]}, 3), "
                         f"got {tip_from.shape} and {tip_to.shape}")
    caught = state.alive & (closest_approach(state, tip_from, tip_to, dt) <= world.capture_radius)
    return state._replace(alive=state.alive & ~caught), caught

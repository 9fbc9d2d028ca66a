"""Floating debris that looks like prey (the ladder's debris tier).

Seeds, husks and drowned insects float on a pond's surface. Seen from below against the sky, a speck the size
of an insect makes the same dark blob as an insect flying a few centimetres higher: the eyes detect it, the
stereo pair triangulates it, and a hunter that takes every blob for prey (the seed report's nearest-first
hunter, assumption 9) swims to it and strikes. The sticky tongue takes what it touches (assumption 4), the
creature spits the speck out, and the strike has caught nothing.

``WorldParams.n_debris`` pieces lie at ``debris_height`` on the flat surface, uniform over the arena at
reset, and drift with the surface water at ``debris_drift`` m/s in one direction per episode. The arena is a
periodic patch of the pond for them (as the leaves' cell is): a piece that drifts out of one side comes
back in at the other, so the lures stay as many until the tongue takes them. They occupy the insect slots
past ``n_insects``' maximum (the last ``n_debris`` of ``max_insects``), flagged in the state's ``debris``
array and never ``alive``: the insects' flight, the captures, the counts, the rewards' potential, the
privileged ``state`` observation, the reachability bound and the oracle see only insects, while the eyes
(features, measurements, pixels) see both alike.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .params import WorldParams


def spawn_debris(rng: np.random.Generator, world: WorldParams) -> tuple[np.ndarray, np.ndarray]:
    """One episode's debris: positions (n_debris, 3) m and their common velocity (3,) m/s (horizontal).

    Draws, in order: the drift direction, then the positions' x and y."""
    heading = rng.uniform(0.0, 2.0 * np.pi)
    a = world.arena_half_width
    xy = rng.uniform(-a, a, size=(world.n_debris, 2))
    pos = np.column_stack([xy, np.full(world.n_debris, world.debris_height)])
    return pos, world.debris_drift * np.array([math.cos(heading), math.sin(heading), 0.0])


def debris_slots(world: WorldParams) -> slice:
    """The insect slots that hold the debris: the last n_debris of max_insects."""
    return slice(world.max_insects - world.n_debris, world.max_insects)


@numba.njit(cache=True)
def drift_debris(pos, vel, debris, half_width, dt, vis):
    """One step of the debris (debris (K,) flags the slots): pos += vel dt, wrapped into the arena's
    periodic patch |x|, |y| <= half_width. A piece that wraps round is another speck to the eyes: its slot's
    last detection vis (K,) is cleared, so the next frame's optical flow does not join the two sides."""
    width = 2.0 * half_width
    for k in range(pos.shape[0]):
        if not debris[k]:
            continue
        for i in range(2):
            x = pos[k, i] + vel[k, i] * dt
            wrapped = (x + half_width) % width - half_width
            if wrapped != x:
                vis[k] = 0
            pos[k, i] = wrapped

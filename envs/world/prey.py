"""Two kinds of prey (the ladder's forage tier): small insects worth 1 and large ones worth more, that fly faster.

Each insect is large with chance ``WorldParams.large_fraction``, drawn at reset after everything else (so a
world without prey kinds draws nothing here and keeps its episodes). A large insect is worth
``large_value`` small ones and flies ``large_speed`` times as fast horizontally as the speed it was spawned
with (larger insects fly faster: Dudley 2000, *The biomechanics of insect flight*, ch. 6). Value is what a
catch earns (the capture reward's weight, `envs.hunt.core`) and what the forage tier's rows count; the eyes
see no size (an 8 mm blob either way), so an observer tells the kinds apart only by their speed.
"""

from __future__ import annotations

import numpy as np

from .params import WorldParams


def spawn_prey(rng: np.random.Generator, world: WorldParams, vel: np.ndarray,
               alive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(value (K,), vel (K, 3)) for one env's spawned insects (vel (K, 3) m/s, alive (K,)): each large with
    chance ``large_fraction`` (one uniform per slot); a large one's value is ``large_value`` and its
    horizontal velocity is ``large_speed`` times the spawned one. Without prey kinds: all worth 1, no draw."""
    K = alive.shape[0]
    value = np.ones(K)
    vel = np.array(vel, dtype=float)
    if not world.prey_kinds:
        return value, vel
    large = (rng.random(K) < world.large_fraction) & np.asarray(alive, dtype=bool)
    value[large] = world.large_value
    vel[large, :2] *= world.large_speed
    return value, vel

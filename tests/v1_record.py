"""Digests of v1 trajectories, the record that every -v1 id keeps its behaviour exactly.

`digest(env_id, **kwargs)` steps the id for `STEPS` steps of seeded uniform random actions (resetting as
episodes end) and hashes every observation, reward, termination and the creature's state, bit for bit.
`tests/data/v1_digests.json` holds the digests the v1 code (commit 0e24c36, before -v2 existed) gave;
`tests/test_versions.py` recomputes them. To regenerate from a checkout of that commit:
``PYTHONPATH=<that checkout> .venv/bin/python tests/v1_record.py tests/data/v1_digests.json``.
"""

from __future__ import annotations

import hashlib
import json
import sys
import warnings

import numpy as np

STEPS = 150
# the ids and keywords recorded: every v1 tier, and the action and observation modes on the standard tier
CASES = [
    *[(name, {}) for name in ("AmphibianHuntEasy-v1", "AmphibianHunt-v1", "AmphibianHuntHard-v1",
                              "AmphibianHuntErratic-v1", "AmphibianHuntEvasive-v1", "AmphibianHuntWaves-v1",
                              "AmphibianHuntLeaves-v1", "AmphibianHuntLatency-v1", "AmphibianHuntDusk-v1",
                              "AmphibianHuntCanopy-v1", "AmphibianHuntForage-v1", "AmphibianHuntCurrent-v1",
                              "AmphibianHuntDebris-v1")],
    ("AmphibianHunt-v1", {"action_mode": "velocity"}),
    ("AmphibianHunt-v1", {"obs_mode": "state"}),
    ("AmphibianHunt-v1", {"obs_mode": "measurements"}),
    ("AmphibianHuntEvasive-v1", {"severity": 1.0}),
    ("AmphibianHuntWaves-v1", {"severity": 0.5}),
]


def case_key(env_id: str, kwargs: dict) -> str:
    return env_id + "".join(f" {k}={v}" for k, v in sorted(kwargs.items()))


def digest(env_id: str, **kwargs) -> str:
    import gymnasium as gym

    import envs  # noqa: F401

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's note that a newer version exists
        env = gym.make(env_id, **kwargs)
    rng = np.random.default_rng(5)
    h = hashlib.sha256()
    obs, _ = env.reset(seed=11)
    for _ in range(STEPS):
        h.update(np.ascontiguousarray(obs, dtype=np.float32).tobytes())
        obs, reward, term, trunc, _ = env.step(rng.uniform(-1, 1, 7).astype(np.float32))
        s = env.unwrapped.state
        h.update(np.array([reward, term, trunc], dtype=np.float64).tobytes())
        h.update(np.ascontiguousarray(s["q"]).tobytes() + np.ascontiguousarray(s["qd"]).tobytes())
        if term or trunc:
            obs, _ = env.reset()
    return h.hexdigest()


def main(path: str) -> None:
    out = {case_key(i, kw): digest(i, **kw) for i, kw in CASES}
    with open(path, "w") as f:
        json.dump(out, f, indent=1, sort_keys=True)
        f.write("\n")


if __name__ == "__main__":
    main(sys.argv[1])

"""Helpers the tests share for playing agents through a native vector env."""

import numpy as np


def first_episode_captures(env, agent, obs, steps: int) -> np.ndarray:
    """Captures per env in the episode each env is in now (``obs`` its current observations), played with
    ``agent.predict`` for at most ``steps`` steps; an env's count freezes when its episode ends."""
    n = env.num_envs
    captures, done, start = np.zeros(n), np.zeros(n, bool), np.ones(n, bool)
    for _ in range(steps + 1):
        a, _ = agent.predict(obs, episode_start=start)
        obs, _, te, tr, info = env.step(a)
        start = te | tr
        captures = np.where(done, captures, info["captures"])
        done |= start
        if done.all():
            break
    return captures


def seen_fraction(env_id: str, severity: float, envs: int = 16, steps: int = 50, seed: int = 0):
    """(The native vector env's batch, the fraction of live insects its eyes saw in stereo) over ``steps``
    resting steps (zero action) of ``envs`` envs of a ladder tier at ``severity``, seeded ``seed``."""
    import gymnasium as gym

    vec = gym.make_vec(env_id, num_envs=envs, vectorization_mode="vector_entry_point", severity=severity)
    vec.reset(seed=seed)
    batch = vec.unwrapped._batch
    vis = alive = 0
    for _ in range(steps):
        vec.step(np.zeros((envs, 7), np.float32))
        vis += batch.S["vis"].sum()
        alive += batch.S["alive"].sum()
    return batch, vis / alive


def random_rollout(env, seed: int = 0, steps: int = 30, action_seed: int | None = None) -> list[np.ndarray]:
    """A single env's trajectory under uniform random torques drawn from ``action_seed`` (default ``seed``):
    the reset observation, then each step's observation with its reward appended; a finished episode resets
    (without a seed) and goes on. Two calls on equal envs give equal lists."""
    from envs.hunt.layout import N_DOF

    rng = np.random.default_rng(seed if action_seed is None else action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, N_DOF).astype(np.float32))
        out.append(np.concatenate([obs, [reward]]))
        if terminated or truncated:
            out.append(env.reset()[0])
    return out

"""The env a run trains on is the registered id's: its tier, its version's physics (`VERSIONS`) and its time
limit. The training wrapper (`pipeline.vec_env.make_vec_env`) and `gym.make_vec` give the same
trajectories from the same seed, for a v1 and a v2 id (a v2 id once trained on v1's integrator)."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)
from envs.hunt.layout import N_DOF
from pipeline.vec_env import make_vec_env


@pytest.mark.parametrize("env_id, integrator", [("AmphibianHunt-v1", "rk4"), ("AmphibianHunt-v2", "rosw"),
                                                ("AmphibianHuntLeaves-v2", "rosw")])
def test_the_training_env_is_the_registered_one(env_id, integrator):
    train = make_vec_env(env_id, 4, seed=3, normalize=False)
    inner = train.unwrapped.venv
    assert inner.config.integrator == integrator
    assert inner.max_episode_steps == gym.spec(env_id).max_episode_steps
    registered = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point")
    obs_t = train.reset()
    obs_r, _ = registered.reset(seed=3)
    np.testing.assert_array_equal(obs_t, obs_r)
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(-1, 1, (4, N_DOF)).astype(np.float32)
        obs_t, rew_t, _, _ = train.step(a)
        obs_r, rew_r, _, _, _ = registered.step(a)
        np.testing.assert_array_equal(obs_t, obs_r)
        np.testing.assert_array_equal(rew_t, rew_r.astype(rew_t.dtype))  # SB3 keeps float32 rewards


def test_env_kwargs_go_over_the_registered_ones():
    inner = make_vec_env("AmphibianHunt-v2", 2, seed=0, normalize=False, obs_mode="state").unwrapped.venv
    assert inner.config.integrator == "rosw" and inner.config.obs_mode == "state"

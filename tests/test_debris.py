"""The debris tier: floating specks that the eyes take for insects (`envs.world.debris`)."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401
from agents import VisualServoAgent
from envs.hunt import HuntConfig
from envs.hunt.vector import HuntingVectorEnv
from envs.world import WorldParams
from envs.world.debris import debris_slots
from pipeline.evaluation import episode_bounds, parse_agents

ID = "AmphibianHuntDebris-v1"


def test_the_debris_floats_in_the_slots_past_the_insects_and_drifts_round_the_arena():
    env = gym.make(ID)  # severity 1: 3 pieces
    env.reset(seed=4)
    s = env.unwrapped.state
    w = env.unwrapped.config.world
    slots = debris_slots(w)
    assert w.n_debris == 3 and slots == slice(5, 8)
    assert np.array_equal(s["debris"], [0] * 5 + [1] * 3) and not s["alive"][slots].any()
    assert s["spawned"] == s["alive"].sum() and s["alive"][5:].sum() == 0  # debris is no insect
    np.testing.assert_array_equal(s["pos"][slots, 2], w.debris_height)
    drift = s["vel"][slots]
    np.testing.assert_allclose(np.linalg.norm(drift, axis=1), w.debris_drift, rtol=1e-12)
    assert np.all(drift == drift[0]) and np.all(drift[:, 2] == 0)  # one surface drift for all
    start = s["pos"][slots].copy()
    a = w.arena_half_width
    for t in range(1, 501):  # 10 s: 0.5 m of drift, so some piece comes back in at the far side
        env.step(np.zeros(7, np.float32))
        p = env.unwrapped.state["pos"][slots]
        expect = (start[:, :2] + drift[:, :2] * t * 0.02 + a) % (2 * a) - a
        np.testing.assert_allclose(p[:, :2], expect, atol=1e-9)
        assert np.all(np.abs(p[:, :2]) <= a)
    assert env.unwrapped.state["debris"][slots].all()


def test_the_eyes_see_the_debris_as_insects_and_the_state_observation_does_not():
    cfg = HuntConfig.from_kwargs("debris")
    env = gym.make(ID)
    env.reset(seed=1)
    s = env.unwrapped.state
    assert s["vis"][5:].all()  # the specks are in view, as insects are (features and the eye images)
    assert s["vis"][5:].sum() == 3
    # the eye images draw them: without the debris the images lose blobs
    pix = gym.make(ID, obs_mode="pixels")
    bare = gym.make(ID, obs_mode="pixels", n_debris=0)
    with_debris, without = pix.reset(seed=1)[0]["eyes"], bare.reset(seed=1)[0]["eyes"]
    assert (with_debris != without).any()
    assert (with_debris.astype(int) - without <= 0).all()  # only darker: blobs added, nothing removed
    # the privileged state observation lists the insects only: the same rows as the world without debris
    st = gym.make(ID, obs_mode="state")
    st0 = gym.make(ID, obs_mode="state", n_debris=0)
    np.testing.assert_array_equal(st.reset(seed=1)[0], st0.reset(seed=1)[0])
    assert cfg.world.max_insects == 8


def test_the_tongue_takes_a_piece_for_nothing_and_the_strike_is_a_miss():
    env = gym.make(ID)
    env.reset(seed=2)
    s = env.unwrapped.state
    k = 6
    s["pos"][k] = s["tip"]  # a piece where the tip is (the geometry is all the capture test reads)
    s["vel"][k] = 0.0
    _, reward, term, _, info = env.step(np.zeros(7, np.float32))
    s = env.unwrapped.state
    assert info["debris_taken"] == 1 and info["captures"] == 0 and info["reward_capture"] == 0.0
    assert not s["debris"][k] and not s["alive"][k] and s["vis"][k] == 0  # taken: gone from the eyes too
    assert not term


def test_the_episode_ends_when_the_insects_are_gone_whatever_debris_is_left():
    env = HuntingVectorEnv(4, scenario="debris")
    env.reset(seed=3)
    S = env._batch.S
    S["alive"][:] = 0  # every insect caught or lost
    obs, rew, term, trunc, info = env.step(np.zeros((4, 7), np.float32))
    assert term.all() and (info["insects_left"] == 0).all()


def test_the_ceilings_see_only_insects():
    """The debris is drawn after everything else: the insects are severity 0's, and so are the reachability
    bound's episodes and the oracle's catches (it hunts the true insects, ignoring the lookalikes)."""
    a = HuntingVectorEnv(6, scenario="debris", severity=1.0)
    b = HuntingVectorEnv(6, scenario="debris", severity=0.0)
    a.reset(seed=10000)
    b.reset(seed=10000)
    A, B = a._batch.S, b._batch.S
    np.testing.assert_array_equal(A["pos"][:, :5], B["pos"][:, :5])
    np.testing.assert_array_equal(A["alive"], B["alive"])
    np.testing.assert_array_equal(episode_bounds(a, ID), episode_bounds(b, ID))


def test_the_height_screen_leaves_the_specks_on_the_water_alone():
    env = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point")
    agent = VisualServoAgent.from_env(env, screen="height", triangulation="exact")
    obs, _ = env.reset(seed=5)
    for _ in range(10):
        obs, *_ = env.step(agent.predict(obs)[0])
    x, active = agent.estimate(), agent.tracker.active
    low = active & (x[..., 2] < agent.gains.screen_height)
    high = active & ~low
    assert low.any() and high.any()
    assert not (agent._huntable() & low).any() and (agent._huntable() == high).all()
    (spec,) = parse_agents("servo:height+imm+exact")
    assert spec.name == "servo:imm+exact+height" and spec.options["screen"] == "height"
    with pytest.raises(ValueError, match="screen"):
        VisualServoAgent.from_env(env, screen="tall")


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"n_debris": 4}, "n_debris"), ({"n_debris": 1.5}, "n_debris"), ({"n_debris": -1}, "n_debris"),
    ({"debris_height": 0.05}, "debris_height"), ({"debris_drift": -0.1}, "debris_drift")])
def test_bad_debris_parameters_are_named(kwargs, name):
    with pytest.raises(ValueError, match=f"WorldParams.{name}"):
        WorldParams(n_insects=(2, 5), **kwargs)


def test_the_rendered_scene_draws_the_specks():
    colour = np.array([120, 80, 40])
    frames = {}
    for kwargs in ({}, {"n_debris": 0}):
        env = gym.make(ID, render_mode="rgb_array", **kwargs)
        env.reset(seed=0)
        env.step(np.zeros(7, np.float32))
        frames[len(kwargs)] = (env.render() == colour).all(axis=-1).sum()
    assert frames[0] > 5 and frames[1] == 0

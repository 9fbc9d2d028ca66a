"""The debris tier: floating specks that the eyes take for insects (`envs.world.debris`)."""

import gymnasium as gym
import numpy as np
import pytest
from episodes import first_episode_captures

import envs  # noqa: F401
from agents import VisualServoAgent
from envs.hunt import HuntConfig
from envs.hunt.vector import HuntingVectorEnv
from envs.world import WorldParams
from envs.world.debris import debris_slots
from pipeline.agent_specs import parse_agents
from pipeline.bounds import episode_bounds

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
    a = w.arena_half_width
    s["pos"][5, :2] = a - 0.01 * np.sign(drift[0, :2])  # one piece 1 cm inside the wall it drifts towards
    start = s["pos"][slots].copy()
    wraps = 0
    for t in range(1, 501):  # 10 s: 0.5 m of drift
        before = env.unwrapped.state["pos"][slots, :2].copy()
        env.step(np.zeros(7, np.float32))
        p = env.unwrapped.state["pos"][slots]
        expect = (start[:, :2] + drift[:, :2] * t * 0.02 + a) % (2 * a) - a
        np.testing.assert_allclose(p[:, :2], expect, atol=1e-9)
        assert np.all(np.abs(p[:, :2]) <= a)
        jumped = (np.abs(p[:, :2] - before) > a).any(axis=1)  # came back in at the far side
        wraps += jumped.sum()
        # a piece that wrapped round is a new detection: no optical flow joins the two sides
        assert not env.unwrapped.state["flow"][slots][jumped].any()
    assert wraps >= 1 and env.unwrapped.state["debris"][slots].all()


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


def test_the_tongue_takes_a_piece_for_nothing():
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
    from agents import OracleAgent

    caught = []
    for severity in (1.0, 0.0):
        env = HuntingVectorEnv(4, scenario="debris", severity=severity, max_episode_steps=400)
        obs, _ = env.reset(seed=10000)
        caught.append(first_episode_captures(env, OracleAgent.from_env(env), obs, 400))
    assert caught[0].sum() > 0
    np.testing.assert_array_equal(caught[0], caught[1])
    a = HuntingVectorEnv(6, scenario="debris", severity=1.0)
    b = HuntingVectorEnv(6, scenario="debris", severity=0.0)
    a.reset(seed=10000)
    b.reset(seed=10000)
    A, B = a._batch.S, b._batch.S
    np.testing.assert_array_equal(A["pos"][:, :5], B["pos"][:, :5])
    np.testing.assert_array_equal(A["alive"], B["alive"])
    np.testing.assert_array_equal(episode_bounds(a, ID), episode_bounds(b, ID))


def test_the_height_screen_leaves_the_specks_on_the_water_alone():
    """A speck 5 cm from the body and an insect 20 cm away (no pixel noise): the report's servo goes for the
    nearer speck, the screened one for the insect; the screen is the servo exactly where nothing is low."""
    targets = {}
    for screen in ("all", "height"):
        env = gym.make_vec(ID, num_envs=1, vectorization_mode="vector_entry_point", pixel_noise=0.0,
                           quantize=False)
        env.reset(seed=0)
        S = env._batch.S
        bx, by = S["q"][0, 1], S["q"][0, 2]
        S["alive"][0], S["debris"][0] = 0, 0
        S["alive"][0, 0], S["debris"][0, 5] = 1, 1
        S["pos"][0, 0], S["pos"][0, 5] = (bx + 0.2, by, 0.06), (bx + 0.05, by, 0.002)
        S["vel"][0] = 0.0
        obs, *_ = env.step(np.zeros((1, 7), np.float32))  # the eyes see the scene as set
        agent = VisualServoAgent.from_env(env, screen=screen, triangulation="exact")
        for _ in range(15):
            obs, *_ = env.step(agent.predict(obs)[0])
        est = agent.estimate()[0, agent.target[0], :3]
        targets[screen] = int(np.argmin(np.linalg.norm(S["pos"][0, [0, 5]] - est, axis=1)))
        assert np.linalg.norm(S["pos"][0, [0, 5][targets[screen]]] - est) < 0.02  # its track is on the object
    assert targets == {"all": 1, "height": 0}
    x = agent.estimate()
    all_servo = VisualServoAgent.from_env(env)
    all_servo.tracker = agent.tracker
    assert (all_servo._huntable(x) == agent.tracker.active).all()  # screen "all": every live track
    (spec,) = parse_agents("servo:height+imm+exact")
    assert spec.name == "servo:imm+exact+height" and spec.options["screen"] == "height"
    with pytest.raises(ValueError, match="screen"):
        VisualServoAgent.from_env(env, screen="tall")


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"n_debris": 4}, "n_debris"), ({"n_debris": 1.5}, "n_debris"), ({"n_debris": -1}, "n_debris"),
    ({"n_debris": 3, "debris_height": 0.05}, "debris_height"), ({"debris_drift": -0.1}, "debris_drift")])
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


def test_the_rows_count_the_specks_taken_and_late_eyes_see_them_too():
    from pipeline.evaluation import evaluate_agent

    (servo,) = parse_agents("servo")
    row = evaluate_agent(servo, ID, 4, 0)
    assert row["mean_debris_taken"] >= 0.0 and "mean_debris_taken" in evaluate_agent(servo, "AmphibianHuntEasy-v1",
                                                                                       2, 0)
    late = gym.make(ID, latency=0.06)
    late.reset(seed=1)
    assert late.unwrapped.state["vis"][5:].all()  # the latency ring holds the specks as the eyes see them
    with pytest.raises(ValueError, match="n_debris needs a flat surface"):
        gym.make(ID, wave_slope=0.1)
    WorldParams(insect_height=(0.001, 0.05))  # without debris its height is inert: no error

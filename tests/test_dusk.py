"""Dim light (`EyeParams.detect_px`) and the ladder's dusk tier, AmphibianHuntDusk-v1; the servo's search sweep."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)
from agents import VisualServoAgent
from agents.servo import sweep_waypoints
from envs.hunt.scenarios import SCENARIOS, tier_params
from envs.world import EyeParams, InsectState, WorldParams, head_position, measure, project, render_eyes
from envs.world.optics import eye_positions
from pipeline.agent_specs import parse_agents


def test_the_sight_range_is_where_an_insects_image_shrinks_to_detect_px():
    world = WorldParams()
    eye = EyeParams(detect_px=2.0)
    r = eye.sight_range(world.insect_radius)
    # the image of the insect's diameter at the sight range is detect_px across, as the renderer draws it
    assert 2 * world.insect_radius * eye.focal_px() / r == pytest.approx(2.0)
    assert r == pytest.approx(0.3585, abs=1e-4) and EyeParams().sight_range(world.insect_radius) == 0.0
    assert EyeParams(detect_px=1.0).sight_range(world.insect_radius) == pytest.approx(2 * r)


def test_an_insect_beyond_the_sight_range_is_hidden_from_the_eyes_and_the_images():
    world = WorldParams()
    head = np.array([[0.0, 0.0, -0.1]])
    alive = np.ones((1, 2), bool)
    pos = np.array([[[0.05, 0.0, 0.06], [0.45, 0.1, 0.06]]])  # one near, one far
    ins = InsectState(pos, np.zeros_like(pos), alive, np.ones(1, int))
    bright, dim = EyeParams(), EyeParams(detect_px=2.0)
    eyes = eye_positions(head, bright)
    _, dist, front = project(eyes, pos, alive, world, bright)
    r = dim.sight_range(world.insect_radius)
    assert dist[0, 0].max() < r < dist[0, 1].min()  # the setting tests what it means to
    assert front[0].all()
    _, _, front = project(eyes, pos, alive, world, dim)
    assert front[0].tolist() == [True, False]
    m = measure(np.random.default_rng(0), head, ins, world, dim)
    assert m.visible[0].tolist() == [True, False] and not m.uv[0, 1].any()
    # the far insect's blob is gone from the images; the near one's stays
    near_only = InsectState(pos, np.zeros_like(pos), np.array([[True, False]]), np.ones(1, int))
    assert np.array_equal(render_eyes(head, ins, world, dim), render_eyes(head, near_only, world, bright))
    assert not np.array_equal(render_eyes(head, ins, world, bright), render_eyes(head, near_only, world, bright))


def test_the_dusk_tier_hides_far_insects_by_severity():
    assert tier_params("dusk", 0.0)["detect_px"] == 0.0 and tier_params("dusk")["detect_px"] == 3.0
    assert SCENARIOS["dusk"]["base"] == "hard"
    seen = {}
    for sev in (0.0, 0.5, 1.0):
        vec = gym.make_vec("AmphibianHuntDusk-v1", num_envs=16, vectorization_mode="vector_entry_point",
                           severity=sev)
        vec.reset(seed=0)
        batch = vec.unwrapped._batch
        vis = alive = 0
        far_seen = 0
        r = batch.config.eye.sight_range(batch.config.world.insect_radius)
        for _ in range(30):
            vec.step(np.zeros((16, 7), np.float32))
            vis += batch.S["vis"].sum()
            alive += batch.S["alive"].sum()
            if r > 0:  # no insect is seen farther than the sight range from both eyes
                far_seen += (batch.S["vis"].astype(bool) & (batch.S["dist"].max(axis=-1) > r)).sum()
        seen[sev] = vis / alive
        assert far_seen == 0
    assert seen[0.0] > 0.95 and seen[0.0] > seen[0.5] > seen[1.0], seen


@pytest.mark.parametrize("value", [-1.0, 17.0, float("nan")])
def test_a_bad_detect_px_is_named(value):
    with pytest.raises(ValueError, match="EyeParams.detect_px must be"):
        EyeParams(detect_px=value)
    with pytest.raises(ValueError, match="EyeParams.detect_px must be"):
        gym.make("AmphibianHuntDusk-v1", detect_px=value)


def test_the_sweep_covers_the_arena_in_lanes_one_sight_range_apart():
    env = gym.make("AmphibianHuntDusk-v1")
    cfg = env.unwrapped.config
    W = sweep_waypoints(cfg)
    r, half = cfg.eye.sight_range(cfg.world.insect_radius), cfg.world.arena_half_width
    lanes = np.unique(W[:, 0])
    assert len(W) == 2 * len(lanes) and np.all(np.diff(lanes) <= r + 1e-12)
    # every point of the arena lies within half a sight range of a lane, across it and along it
    grid = np.linspace(-half, half, 41)
    assert np.abs(grid[:, None] - lanes[None]).min(axis=1).max() <= 0.5 * r + 1e-12
    assert np.abs(W[:, 1]).max() + 0.5 * r >= half - 1e-12
    # boustrophedon: consecutive waypoints share a lane or an end
    for a, b in zip(W[:-1], W[1:], strict=True):
        assert a[0] == b[0] or a[1] == b[1]
    bright = sweep_waypoints(gym.make("AmphibianHuntHard-v1").unwrapped.config)
    assert bright.shape == (2, 2) and np.all(bright == 0.0)  # unlimited sight: the search waits at the centre
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="sweep_spacing must be a number > 0"):
            sweep_waypoints(cfg, bad)


def test_a_sweeping_servo_swims_to_find_what_a_holding_one_waits_for():
    """With nothing in sight, the report's servo holds still and the sweeping one swims its lanes until it
    finds an insect."""
    starts = {}
    for search in ("hold", "sweep"):
        env = gym.make("AmphibianHuntDusk-v1")
        agent = VisualServoAgent.from_env(env, search=search)
        obs, _ = env.reset(seed=0)
        S = env.unwrapped._batch.S
        start = True
        travelled = 0.0
        seen = False
        for _ in range(300):
            prev = head_position(agent.model, S["q"])[0]
            action, _ = agent.predict(obs, episode_start=np.array([start]))
            start = False
            obs, *_ = env.step(action)
            travelled += np.linalg.norm(head_position(agent.model, S["q"])[0][:2] - prev[:2])
            seen |= bool(S["vis"][0].any())
        starts[search] = (travelled, seen)
    assert not starts["hold"][1]  # this episode's insects stay out of sight of the resting servo
    assert starts["hold"][0] < 1e-9 and starts["sweep"][0] > 1.0 and starts["sweep"][1], starts
    with pytest.raises(ValueError, match="search must be one of"):
        VisualServoAgent.from_env(gym.make("AmphibianHuntDusk-v1"), search="spiral")
    (spec,) = parse_agents("servo:sweep+earliest_exit")
    assert spec.name == "servo:earliest_exit+sweep" and spec.options == {"target_order": "earliest_exit",
                                                                         "search": "sweep"}


def test_a_new_episode_starts_its_sweep_afresh():
    env = gym.make("AmphibianHuntDusk-v1")
    agent = VisualServoAgent.from_env(env, search="sweep")
    obs, _ = env.reset(seed=0)
    agent.predict(obs, episode_start=np.array([True]))
    agent.sweep_dir[:] = -1  # as if the last episode had turned back at a lane's end
    agent.waypoint[:] = 3
    agent.predict(obs, episode_start=np.array([True]))
    assert agent.sweep_dir.tolist() == [1]
    nearest = np.linalg.norm(agent.waypoints - head_position(agent.model, env.unwrapped._batch.S["q"])[0, :2],
                             axis=1).argmin()
    assert agent.waypoint[0] in (nearest, nearest + 1)  # the search starts again at the nearest lane end


def test_the_oracle_sees_past_dim_light():
    """Privileged: on dusk its actions are the ones it takes in hard's world (the same episodes), bit for bit."""
    from agents import OracleAgent

    actions = {}
    for env_id in ("AmphibianHuntHard-v1", "AmphibianHuntDusk-v1"):
        vec = gym.make_vec(env_id, num_envs=8, vectorization_mode="vector_entry_point")
        obs, _ = vec.reset(seed=5)
        oracle = OracleAgent.from_env(vec)
        start = np.ones(8, bool)
        out = []
        for _ in range(120):
            a, _ = oracle.predict(obs, episode_start=start)
            start[:] = False
            out.append(a)
            obs, *_ = vec.step(a)
        actions[env_id] = np.array(out)
    np.testing.assert_array_equal(actions["AmphibianHuntHard-v1"], actions["AmphibianHuntDusk-v1"])

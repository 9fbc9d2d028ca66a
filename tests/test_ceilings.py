"""The clairvoyant reachability bound (envs.world.ceiling) and the normalized capture rate (pipeline.stats)."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from episodes import first_episode_captures

import envs  # noqa: F401
from agents import RandomAgent, VisualServoAgent
from envs.creature import CreatureModel
from envs.hunt import HuntingVectorEnv
from envs.hunt.config import HuntConfig
from envs.hunt.introspect import hunt_batch
from envs.world import head_position
from envs.world.ceiling import ReachModel, reachability_counts
from pipeline.bounds import episode_bounds
from pipeline.stats import normalized_capture_rate, normalized_capture_rate_ci

IDS = {"easy": "AmphibianHuntEasy-v1", "standard": "AmphibianHunt-v1", "hard": "AmphibianHuntHard-v1"}


def hard_model(**changes):
    model = ReachModel.from_config(HuntConfig.from_kwargs("hard"), 1500)
    return dataclasses.replace(model, **changes)


def counts_for(model, insects, head):
    """insects: [(x, y, z, vx, vy, vz)], one episode with the head at (x, y)."""
    K = 8
    pos, vel, alive = np.zeros((1, K, 3)), np.zeros((1, K, 3)), np.zeros((1, K), bool)
    for k, row in enumerate(insects):
        pos[0, k], vel[0, k], alive[0, k] = row[:3], row[3:], True
    return reachability_counts(model, pos, vel, alive, np.array([head], float))[0]


@pytest.mark.parametrize("tier", list(IDS))
def test_the_bound_is_a_fraction_in_0_1_and_no_more_than_the_insects_reachable_one_at_a_time(tier):
    env = gym.make_vec(IDS[tier], num_envs=12, vectorization_mode="vector_entry_point")
    env.reset(seed=10000)
    c = episode_bounds(env, IDS[tier])
    spawned, best, alone = c.T
    assert (spawned >= 1).all() and (0 <= best).all() and (best <= alone).all() and (alone <= spawned).all()
    bound = (best / spawned).mean()
    assert 0 < bound <= 1
    if tier != "hard":  # static or slow insects in a closed arena: all of them, whatever the start
        assert (best == spawned).all()


def test_an_insect_leaving_before_the_fastest_body_gets_there_is_unreachable_and_near_it_is_not():
    m = hard_model()
    # 0.45 m out, flying out at 0.1 m/s: gone within 0.5 s
    leaving = [(0.45, 0.0, 0.06, 0.1, 0.0, 0.0)]
    assert counts_for(m, leaving, (-0.5, 0.0))[1] == 0  # 0.76 m beyond the tongue's reach: > 0.5 s at 1.2 m/s
    assert counts_for(m, leaving, (0.3, 0.0))[1] == 1
    # across the tongue's plane (y) there is no reach: the same insect 0.3 m aside in y is a swim
    assert counts_for(m, [(0.45, 0.3, 0.06, 0.1, 0.0, 0.0)], (0.45, 0.0))[1] == 1
    assert counts_for(m, [(0.45, 0.45, 0.06, 0.1, 0.0, 0.0)], (0.45, -0.45))[1] == 0  # 0.9 m in 0.5 s


def test_two_insects_leaving_at_opposite_walls_can_each_be_caught_but_not_both():
    """The order matters: the program counts what one body can do in sequence, not each insect alone."""
    m = hard_model()
    both = [(0.45, 0.0, 0.06, 0.1, 0.0, 0.0), (-0.45, 0.0, 0.06, -0.1, 0.0, 0.0)]
    spawned, best, alone = counts_for(m, both, (0.0, 0.0))
    assert (spawned, best, alone) == (2, 1, 2)
    # with all the time in the world (no walls to leave by: a bouncing arena) both are caught
    spawned, best, alone = counts_for(dataclasses.replace(m, leave=False), both, (0.0, 0.0))
    assert best == 2


def test_a_faster_body_never_catches_fewer():
    env = gym.make_vec(IDS["hard"], num_envs=16, vectorization_mode="vector_entry_point")
    env.reset(seed=321)
    S = env._batch.S
    head = head_position(CreatureModel(env.config.creature), S["q"])
    base = hard_model()
    counts = [reachability_counts(dataclasses.replace(base, speed=v), S["pos"], S["vel"], S["alive"].astype(bool),
                                  head)[:, 1] for v in (0.4, 0.7, base.speed)]
    assert (counts[0] <= counts[1]).all() and (counts[1] <= counts[2]).all() and counts[0].sum() < counts[2].sum()


def test_the_real_body_is_never_faster_than_the_bound_assumes():
    """Full force on both body actuators and bang-bang torques on every joint (the tongue chain's reactions
    included): the body's speed stays below the model's, and its distance from the start below the
    first leg's accelerate-then-cruise profile."""
    n, steps = 16, 200
    env = HuntingVectorEnv(n, scenario="hard")
    env.reset(seed=5)
    m = ReachModel.from_config(env.config, 1500)
    rng = np.random.default_rng(0)
    S = env._batch.S
    start = S["q"][:, 1:3].copy()
    direction = rng.choice([-1.0, 1.0], size=(n, 2))
    top, far = 0.0, 0.0
    for t in range(1, steps + 1):
        a = np.sign(rng.uniform(-1, 1, (n, 7)))
        a[:, 1:3] = direction
        env.step(a)
        speed = np.hypot(S["qd"][:, 1], S["qd"][:, 2])
        top = max(top, speed.max())
        d = np.hypot(*(S["q"][:, 1:3] - start).T)
        time = t * m.dt
        t_acc = m.speed / m.accel
        profile = 0.5 * m.accel * time**2 if time < t_acc else m.speed * time - 0.5 * m.speed * t_acc
        far = max(far, (d / profile).max())
    assert 0.8 * m.speed < top < m.speed  # the diagonal's terminal speed is reached, never the margin
    assert far < 1.0


def test_no_agent_catches_more_than_the_bound_in_any_episode():
    n = 8
    totals = []
    for make in (lambda env: VisualServoAgent.from_env(env), lambda env: RandomAgent(0)):
        env = HuntingVectorEnv(n, scenario="hard", max_episode_steps=1500)
        agent = make(env)
        obs, _ = env.reset(seed=77)
        best = episode_bounds(env, IDS["hard"])[:, 1]
        captures = first_episode_captures(env, agent, obs, 1500)
        assert (captures <= best).all(), (captures, best)
        totals.append(captures.sum())
    assert totals[0] > 0  # the servo catches: the comparison is not vacuous


def test_normalized_rate_is_the_rate_over_the_bound_with_a_paired_interval():
    rate = np.array([1.0, 0.5, 0.25, 0.8])
    bound = np.array([1.0, 0.5, 0.5, 1.0])
    assert normalized_capture_rate(rate, bound) == pytest.approx(rate.mean() / bound.mean())
    point, lo, hi = normalized_capture_rate_ci(rate, bound, reps=2000, seed=1)
    assert point == pytest.approx(rate.mean() / bound.mean()) and lo <= point <= hi
    # episodes resampled together: an agent at its ceiling in every episode is exactly 1, whatever the draw
    assert normalized_capture_rate_ci(bound, bound, reps=2000, seed=1) == pytest.approx((1.0, 1.0, 1.0))
    assert np.isnan(normalized_capture_rate(np.zeros(3), np.zeros(3)))
    with pytest.raises(ValueError, match="one shape"):
        normalized_capture_rate(rate, bound[:2])


def test_the_report_bounds_erratic_flight_on_the_episodes_own_draws():
    # evaluate.py's per-episode bound on the erratic tier flies each episode's own flight draws (without
    # them the bound refuses: the insects' paths are not known)
    env = gym.make_vec("AmphibianHuntErratic-v1", num_envs=4, vectorization_mode="vector_entry_point")
    env.reset(seed=5)
    counts = episode_bounds(env, "AmphibianHuntErratic-v1")
    assert counts.shape == (4, 3) and (counts[:, 1] <= counts[:, 0]).all() and counts[:, 0].min() >= 1
    batch = hunt_batch(env)[1]
    S = batch.S
    model = ReachModel.from_config(env.unwrapped.config, gym.spec("AmphibianHuntErratic-v1").max_episode_steps)
    head = head_position(CreatureModel(env.unwrapped.config.creature), S["q"])
    with pytest.raises(ValueError, match="flight_noise"):
        reachability_counts(model, S["pos"], S["vel"], S["alive"].astype(bool), head)
    own = batch.flight_noise(range(4), model.steps)
    again = reachability_counts(model, S["pos"], S["vel"], S["alive"].astype(bool), head, own)
    np.testing.assert_array_equal(again, counts)

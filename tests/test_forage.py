"""Prey kinds and stamina (`envs.world.prey`, `HuntConfig.fatigue`) and the ladder's forage tier,
AmphibianHuntForage-v1: values drawn and flown as documented, catches earn their value, the stamina ends the
episode, the bound counts value, and the planners choose by value."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the ids)
from agents import OracleAgent
from agents.planner import _better, make_plan, plan_targets
from agents.servo import prey_value_estimate
from envs.hunt import HuntConfig
from envs.hunt.scenarios import tier_params
from envs.world import WorldParams
from envs.world.ceiling import ReachModel, reachability_counts, reachability_values
from envs.world.prey import spawn_prey
from pipeline.agent_specs import parse_agents
from pipeline.evaluation import evaluate_agent
from pipeline.report import headline_table


def test_without_prey_kinds_every_insect_is_worth_one_and_nothing_is_drawn():
    rng = np.random.default_rng(0)
    before = rng.bit_generator.state
    vel = np.arange(24, dtype=float).reshape(8, 3)
    value, out = spawn_prey(rng, WorldParams(), vel, np.ones(8, bool))
    assert value.tolist() == [1.0] * 8 and np.array_equal(out, vel)
    assert rng.bit_generator.state == before


def test_large_prey_are_drawn_at_their_fraction_worth_their_value_and_fly_faster_horizontally():
    world = WorldParams(large_fraction=0.3, large_value=5.0, large_speed=1.5)
    rng = np.random.default_rng(1)
    alive = np.arange(8) < 6
    large = 0
    for _ in range(1000):
        vel = rng.normal(size=(8, 3))
        value, out = spawn_prey(rng, world, vel, alive)
        assert set(value.tolist()) <= {1.0, 5.0} and (value[~alive] == 1.0).all()
        big = value == 5.0
        large += big.sum()
        np.testing.assert_array_equal(out[big, :2], 1.5 * vel[big, :2])
        np.testing.assert_array_equal(out[~big], vel[~big])
        np.testing.assert_array_equal(out[:, 2], vel[:, 2])
    assert large / 6000 == pytest.approx(0.3, abs=0.02)


def test_the_forage_tier_at_full_severity_spawns_its_prey_kinds():
    p = tier_params("forage")
    assert (p["large_fraction"], p["large_value"], p["large_speed"], p["fatigue"]) == (0.3, 5.0, 1.5, 0.5)
    vec = gym.make_vec("AmphibianHuntForage-v1", num_envs=64, vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    S = vec.unwrapped._batch.S
    alive = S["alive"].astype(bool)
    np.testing.assert_array_equal(S["value_spawned"], np.where(alive, S["value"], 0).sum(axis=1))
    speed = np.hypot(S["vel"][..., 0], S["vel"][..., 1])
    big, small = alive & (S["value"] == 5.0), alive & (S["value"] == 1.0)
    assert big.sum() > 20 and small.sum() > 60
    assert speed[small].min() >= 0.03 and speed[small].max() <= 0.10
    assert speed[big].min() >= 0.045 and speed[big].max() <= 0.15 + 1e-12 and speed[big].max() > 0.10


def test_a_catch_earns_the_caught_insects_value_and_the_info_sums_it():
    vec = gym.make_vec("AmphibianHuntForage-v1", num_envs=24, vectorization_mode="vector_entry_point", fatigue=0.0)
    oracle = OracleAgent.from_env(vec)
    obs, info = vec.reset(seed=3)
    S = vec.unwrapped._batch.S
    start = np.ones(24, bool)
    earned = {1.0: 0, 5.0: 0}
    for _ in range(600):
        value_before, alive_before = S["value"].copy(), S["alive"].astype(bool)
        caught_before = S["value_caught"].copy()
        reset_now = start & (S["t"] > 0)  # next-step autoreset: envs that ended last step reset in this one
        obs, _, term, trunc, info = vec.step(oracle.predict(obs, episode_start=start)[0])
        start = term | trunc
        for b in np.flatnonzero(~reset_now):
            gone = alive_before[b] & ~S["alive"][b].astype(bool)
            got = info["value_caught"][b] - caught_before[b]
            assert info["reward_capture"][b] == pytest.approx(got)  # w_capture 1: the value earned
            if got > 0:
                assert got in (value_before[b][gone].sum(), *value_before[b][gone])
                for v in value_before[b][gone]:
                    earned[v] = earned.get(v, 0) + 1
        assert (info["value_caught"] <= info["value_spawned"] + 1e-12).all()
    assert earned[1.0] > 5 and earned[5.0] > 2  # both kinds were caught


def test_the_stamina_ends_the_episode_when_the_work_reaches_its_budget():
    budget = 0.1  # J
    env = gym.make("AmphibianHuntForage-v1", fatigue=1 / budget)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    energy = 0.0
    for _t in range(1500):
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, 7).astype(np.float32))
        if term:
            break
        assert not info["exhausted"] and info["energy"] < budget
        energy = info["energy"]
    assert term and info["exhausted"] and info["insects_left"] > 0
    assert energy < budget <= info["energy"]
    # tireless (fatigue 0), the same actions go on
    env0 = gym.make("AmphibianHuntForage-v1", fatigue=0.0)
    env0.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(_t + 1):
        _, _, term0, _, info0 = env0.step(rng.uniform(-1, 1, 7).astype(np.float32))
    assert not info0["exhausted"] and (not term0 or info0["insects_left"] == 0)


@pytest.mark.parametrize(("kwargs", "name"), [({"large_fraction": 1.5}, "large_fraction"),
                                              ({"large_value": 0.5}, "large_value"),
                                              ({"large_speed": float("nan")}, "large_speed"),
                                              ({"fatigue": -1.0}, "fatigue"),
                                              ({"large_speed": 100.0, "speed": 0.5}, "large_speed")])
def test_bad_prey_and_stamina_parameters_are_value_errors_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        gym.make("AmphibianHuntForage-v1", **kwargs)


def test_the_value_bound_is_the_counts_with_unit_values_and_takes_the_valuable_one_it_can_reach():
    cfg = HuntConfig.from_kwargs("hard")
    model = ReachModel.from_config(cfg, 1500)
    vec = gym.make_vec("AmphibianHuntHard-v1", num_envs=32, vectorization_mode="vector_entry_point")
    vec.reset(seed=5)
    S = vec.unwrapped._batch.S
    from envs.creature import CreatureModel
    from envs.world import head_position

    head = head_position(CreatureModel(cfg.creature), S["q"])
    alive = S["alive"].astype(bool)
    counts = reachability_counts(model, S["pos"], S["vel"], alive, head)
    values = reachability_values(model, S["pos"], S["vel"], alive, head, np.ones(alive.shape))
    np.testing.assert_array_equal(values, counts[:, :2].astype(float))
    # two insects: one next to the head, one leaving the arena at once (no body reaches it)
    pos = np.array([[[0.02, 0.0, 0.05], [0.499, 0.4, 0.05]]])
    vel = np.array([[[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]])
    head = np.array([[0.0, 0.0]])
    two = np.ones((1, 2), bool)
    assert reachability_counts(model, pos, vel, two, head)[0].tolist() == [2, 1, 1]
    for v, best in (([1.0, 5.0], 1.0), ([5.0, 1.0], 5.0)):
        np.testing.assert_array_equal(reachability_values(model, pos, vel, two, head, np.array([v]))[0],
                                      [6.0, best])


def test_the_best_order_trades_a_near_small_insect_for_a_far_valuable_one():
    pos = np.array([[[0.1, 0.0, 0.05], [-0.3, 0.0, 0.05]]])
    vel = np.zeros_like(pos)
    alive = np.ones((1, 2), bool)
    head = np.zeros((1, 3))
    out = np.empty(1, dtype=np.int64)
    # 0.8 s: time for one catch only (0.27 s for the near one, 0.6 s for the far one, 1.03 s for both)
    args = (head, np.array([0.8]), np.array([-1]), np.array([True]), make_plan("best", 0.6, 0.1, 0.0, 0.5, True, 0.02),
            out)
    plan_targets(pos, vel, alive, np.ones((1, 2)), *args)
    assert out[0] == 0  # worth the same: the near one
    plan_targets(pos, vel, alive, np.array([[1.0, 5.0]]), *args)
    assert out[0] == 1  # the far one is worth five


def test_the_servos_value_guess_is_bayes_on_the_speed():
    cfg = HuntConfig.from_kwargs("forage")
    est = prey_value_estimate(np.array([0.035, 0.07, 0.12, 0.2]), cfg)
    post = (0.3 / 1.5) / (0.3 / 1.5 + 0.7)  # both kinds' densities in the overlap [0.045, 0.10]
    np.testing.assert_allclose(est, [1.0, 1.0 + 4.0 * post, 5.0, 5.0])
    assert prey_value_estimate(np.array([0.07, 0.5]), HuntConfig.from_kwargs("hard")).tolist() == [1.0, 1.0]


def test_rows_report_the_value_caught_and_equal_the_capture_figures_where_insects_are_alike():
    (servo,) = parse_agents("servo")
    hard = evaluate_agent(servo, "AmphibianHuntHard-v1", 6, 0)
    assert hard["value_rate"] == hard["capture_rate"] and hard["value_bound"] == hard["reachability_bound"]
    assert hard["normalized_value_rate"] == hard["normalized_capture_rate"]
    forage = evaluate_agent(servo, "AmphibianHuntForage-v1", 6, 0)
    assert 0.0 <= forage["value_rate"] <= 1.0 and forage["mean_value_caught"] > 0
    assert forage["value_bound"] is not None and 0 < forage["value_bound"] <= 1.0
    assert forage["value_rate"] != forage["capture_rate"]  # these episodes hold large prey
    assert "value rate" not in headline_table([hard])
    table = headline_table([hard, forage])
    assert "| servo | AmphibianHuntForage-v1 | " + f"{forage['value_rate']:.3f}" in table.split("value rate")[1]


def test_equal_plan_values_summed_in_another_order_tie_and_fall_to_the_time_rules():
    a, b = 0.1 + 0.2 + 0.3, 0.3 + 0.2 + 0.1
    assert a != b  # the last bit differs
    assert not _better(a, 1.0, 5.0, b, 1.0, 4.0) and _better(a, 1.0, 4.0, b, 1.0, 5.0)  # soonest wins
    assert _better(a, 2.0, 5.0, b, 1.0, 4.0)  # then the most time to spare
    assert _better(2.0, 0.0, 9.0, 1.0, 5.0, 1.0) and not _better(1.0, 5.0, 1.0, 2.0, 0.0, 9.0)  # value first

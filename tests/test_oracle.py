"""The privileged oracle (agents.OracleAgent): its API, its planner, and where it sits between the servo and
the reachability bound; `evaluate.py --agents oracle`."""

import dataclasses
import json
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from episodes import first_episode_captures

import envs  # noqa: F401
import evaluate
from agents import OracleAgent, VisualServoAgent
from agents.oracle import oracle_config, oracle_gains
from agents.planner import ORDERS, PLAN_OVERHEAD, PLAN_SPEED, make_plan, plan_targets
from agents.servo import ServoGains
from envs.hunt import HuntingEnv, HuntingVectorEnv
from envs.hunt.introspect import true_states
from envs.hunt.layout import N_DOF
from envs.world.ceiling import ReachModel
from pipeline.bounds import episode_bounds

HARD = "AmphibianHuntHard-v1"


def play(env, agent, steps):
    """Captures per env in its first episode."""
    obs, _ = env.reset(seed=env.test_seed)
    return first_episode_captures(env, agent, obs, steps)


def test_on_hard_the_oracle_catches_at_least_what_the_servo_does_and_never_more_than_the_bound():
    n, seed = 10, 4000
    results = {}
    for name, make in (("servo", VisualServoAgent.from_env), ("oracle", OracleAgent.from_env)):
        env = gym.make_vec(HARD, num_envs=n, vectorization_mode="vector_entry_point")
        env.test_seed = seed
        results[name] = play(env, make(env), 1500)
    env.reset(seed=seed)  # the episodes' first states again
    best = episode_bounds(env, HARD)[:, 1]
    assert results["oracle"].sum() >= results["servo"].sum() > 0
    assert (results["oracle"] <= best).all(), (results["oracle"], best)
    assert (results["servo"] <= best).all()


def test_from_env_predict_shapes_dtype_and_action_bounds():
    single = gym.make("AmphibianHuntHard-v1")  # wrapped: TimeLimit, order enforcing, checker
    agent = OracleAgent.from_env(single)
    assert agent.n_envs == 1 and agent.max_episode_steps == 1500 and agent.order == "best"
    obs, _ = single.reset(seed=1)
    for t in range(60):
        a, state = agent.predict(obs, episode_start=np.array([t == 0]))
        assert a.shape == (N_DOF,) and a.dtype == np.float32 and state is None
        assert np.isfinite(a).all() and np.abs(a).max() <= 1.0
        obs, *_ = single.step(a)
    assert agent.target[0] >= 0  # it has chosen an insect
    vec = HuntingVectorEnv(5, scenario="hard", max_episode_steps=40)  # autoresets along the way
    agent = OracleAgent.from_env(vec, order="earliest_exit")
    obs, _ = vec.reset(seed=2)
    start = np.ones(5, bool)
    for _ in range(100):
        a, _ = agent.predict(obs, episode_start=start)
        assert a.shape == (5, N_DOF) and a.dtype == np.float32 and np.abs(a).max() <= 1.0
        obs, _, te, tr, _ = vec.step(a)
        start = te | tr
    assert agent.states is true_states(vec)  # it reads the env's live records, not a copy
    pixels = HuntingEnv("easy", obs_mode="pixels")  # the oracle needs no features
    obs, _ = pixels.reset(seed=0)
    assert OracleAgent.from_env(pixels).predict(obs)[0].shape == (N_DOF,)


def test_bad_use_is_refused():
    with pytest.raises(ValueError, match="action_mode must be 'torque'"):
        OracleAgent.from_env(HuntingEnv("easy", action_mode="velocity"))
    with pytest.raises(ValueError, match="order must be one of"):
        OracleAgent.from_env(HuntingEnv("easy"), order="random")
    with pytest.raises(ValueError, match="AmphibianHunt env"):
        OracleAgent.from_env(gym.make("CartPole-v1"))
    agent = OracleAgent.from_env(HuntingVectorEnv(3, scenario="easy"))
    with pytest.raises(ValueError, match="obs holds 2 envs"):
        agent.predict(np.zeros((2, 88), np.float32))


def test_the_planner_targets_the_insect_about_to_leave_unless_told_nearest():
    """One insect hovers beside the head, one is 0.25 m off, 0.15 m from the wall and flying out at 0.1 m/s:
    catch the leaving one first and there is time for both; the nearest first loses it."""
    pos = np.zeros((1, 8, 3))
    vel = np.zeros((1, 8, 3))
    alive = np.zeros((1, 8), bool)
    pos[0, 0], pos[0, 1] = (0.05, 0.0, 0.06), (0.35, 0.0, 0.06)
    vel[0, 1] = (0.1, 0.0, 0.0)
    alive[0, :2] = True
    head = np.array([[0.0, 0.0, -0.02]])
    chosen = {}
    for order in ORDERS:
        out = np.empty(1, np.int64)
        plan_targets(pos, vel, alive, np.ones((1, 8)), head, np.array([20.0]), np.array([-1]), np.array([True]),
                     make_plan(order, 0.6, 0.1, 0.1, 0.5, True, 0.02), out)
        chosen[order] = int(out[0])
    assert chosen == {"best": 1, "earliest_exit": 1, "nearest": 0}
    # in a closed arena nothing leaves: the best order takes the near one first
    out = np.empty(1, np.int64)
    plan_targets(pos, vel, alive, np.ones((1, 8)), head, np.array([20.0]), np.array([-1]), np.array([True]),
                 make_plan("best", 0.6, 0.1, 0.1, 0.5, False, 0.02), out)
    assert out[0] == 0


def test_evaluate_cli_reports_the_oracle_the_bound_and_normalized_rates(tmp_path, capsys):
    out = tmp_path / "r"
    rc = evaluate.main(["--agents", "oracle,servo,oracle:nearest", "--env", "AmphibianHuntEasy-v1,AmphibianHuntHard-v1",
                        "--episodes", "3", "--seed", "10000", "--out", str(out), "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    report = json.loads((out / "report.json").read_text())
    assert [r["agent"] for r in report["results"]] == ["oracle", "servo", "oracle:nearest"] * 2
    assert [r["algo"] for r in report["results"]][:3] == ["oracle", "servo", "oracle"]
    assert set(report["reachability_bound"]) == {"AmphibianHuntEasy-v1", HARD}
    for row in report["results"]:
        assert 0 < row["reachability_bound"] <= 1
        assert row["normalized_capture_rate"] == pytest.approx(row["capture_rate"] / row["reachability_bound"])
        lo, hi = row["normalized_capture_rate_ci95"]
        assert lo <= row["normalized_capture_rate"] <= hi
        assert report["reachability_bound"][row["env"]]["reachability_bound"] == row["reachability_bound"]
    easy = [r for r in report["results"] if r["env"] == "AmphibianHuntEasy-v1"]
    assert all(r["reachability_bound"] == 1.0 and r["capture_rate"] == 1.0 for r in easy)
    md = (out / "report.md").read_text()
    assert "| oracle | AmphibianHuntHard-v1 |" in md and "normalized" in md and "reachability bound" in md
    assert evaluate.main(["--agents", "oracle:fastest", "--episodes", "1", "--out", str(tmp_path / "x"),
                          "--no-progress"]) == 2
    assert "unknown oracle order 'fastest'" in capsys.readouterr().err


def _oracle_section() -> str:
    text = (Path(__file__).resolve().parents[1] / "docs" / "servo.md").read_text()
    return text[text.index("## The oracle"):]


def test_the_oracles_gains_differ_from_the_servos_only_in_the_documented_fields():
    """configs/oracle.yaml lists the gains the oracle sets apart; every other gain is configs/servo.yaml's, and
    docs/servo.md's oracle section names (in its gains table) exactly the ones that differ."""
    servo, oracle = ServoGains.from_yaml(), oracle_gains()
    differ = {f.name for f in dataclasses.fields(ServoGains) if getattr(servo, f.name) != getattr(oracle, f.name)}
    assert differ == set(oracle_config()["gains"]) and differ  # no override that equals the servo's
    table = re.findall(r"^ *\| `(\w+)` \| [^|]+ \| [^|]+ \|", _oracle_section(), flags=re.M)
    assert set(table) == differ | {"plan_speed", "plan_overhead"}, table
    agent = OracleAgent.from_env(HuntingVectorEnv(2, scenario="hard"))
    assert agent.gains == oracle and agent.strike_tilt
    assert (agent.plan_speed, agent.plan_overhead) == (oracle_config()["plan_speed"], oracle_config()["plan_overhead"])
    # the servo keeps its own gains and its planner model (servo:earliest_exit plans with PLAN_SPEED/OVERHEAD)
    assert VisualServoAgent.from_env(HuntingVectorEnv(2, scenario="hard")).gains == servo
    assert (PLAN_SPEED, PLAN_OVERHEAD) == (0.6, 0.1)


def test_the_oracle_stays_within_the_actuator_and_speed_limits():
    """Its speed cap is one the body can swim (the bound's body: the terminal speed at full force, with its
    margin) and its planner never models a faster body than the cap; on 8 hard episodes its actions stay in
    [-1, 1] and its head never outruns the bound's body."""
    env = gym.make_vec(HARD, num_envs=8, vectorization_mode="vector_entry_point")
    agent = OracleAgent.from_env(env)
    bound_speed = ReachModel.from_config(env.config, 1500).speed
    assert agent.plan_speed <= agent.gains.max_body_speed < bound_speed
    obs, _ = env.reset(seed=5000)
    start, fastest = np.ones(8, bool), 0.0
    S = true_states(env)
    for _ in range(400):
        a, _ = agent.predict(obs, episode_start=start)
        assert a.dtype == np.float32 and np.isfinite(a).all() and np.abs(a).max() <= 1.0
        obs, _, te, tr, _ = env.step(a)
        start = te | tr
        fastest = max(fastest, float(np.hypot(S["qd"][:, 1], S["qd"][:, 2]).max()))
    assert 0.5 * agent.gains.max_body_speed < fastest < bound_speed, fastest

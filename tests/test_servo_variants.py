"""The servo's classical variants: ``VisualServoAgent(target_order="earliest_exit")``, the oracle's
earliest-exit planner on the servo's own tracks (``evaluate.py --agents servo:earliest_exit``), and
``tracker="imm"``, interacting-multiple-model tracking (``servo:imm``, ``servo:earliest_exit+imm``)."""

import hashlib
import json

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401
import evaluate
from agents import VisualServoAgent
from agents.errors import ConfigError
from agents.servo import APPROACH, TARGET_ORDERS, TRACKERS
from agents.tracking import IMMTracker, InsectTracker
from envs.world import head_position
from pipeline.agent_specs import parse_agents

HARD = "AmphibianHuntHard-v1"
# the actions of the default servo on 24 hard envs, seed 123, 400 steps, before the variants existed
DEFAULT_HASH = "3477c657161442a7ed18ac36cce8bfc6ce67b5b04fb789af7c1d8b8ab46129e9"


def action_hash(agent, env, steps, seed):
    obs, _ = env.reset(seed=seed)
    h, start = hashlib.sha256(), np.ones(env.num_envs, bool)
    for _ in range(steps):
        a, _ = agent.predict(obs, episode_start=start)
        h.update(a.tobytes())
        obs, _, te, tr, _ = env.step(a)
        start = te | tr
    return h.hexdigest()


def test_the_default_is_nearest_first_and_bit_identical_to_the_servo_before_the_variants():
    env = gym.make_vec(HARD, num_envs=24, vectorization_mode="vector_entry_point")
    agent = VisualServoAgent.from_env(env)
    assert agent.target_order == "nearest" and agent.tracker_name == "kalman"
    assert type(agent.tracker) is InsectTracker
    assert action_hash(agent, env, 400, 123) == DEFAULT_HASH
    small = gym.make_vec(HARD, num_envs=4, vectorization_mode="vector_entry_point")
    explicit = VisualServoAgent.from_env(small, target_order="nearest", tracker="kalman")
    assert action_hash(explicit, small, 100, 5) == action_hash(VisualServoAgent.from_env(small), small, 100, 5)


def test_the_imm_servo_tracks_with_imm_and_acts_otherwise_on_erratic_flight():
    env = gym.make_vec("AmphibianHuntErratic-v1", num_envs=4, vectorization_mode="vector_entry_point")
    hashes = {}
    for tracker in TRACKERS:
        agent = VisualServoAgent.from_env(env, tracker=tracker)
        assert agent.tracker_name == tracker
        assert isinstance(agent.tracker, IMMTracker) == (tracker == "imm")
        hashes[tracker] = action_hash(agent, env, 150, 3)
    tr = agent.tracker  # the IMM one, after 150 frames
    assert tr.active.any()
    np.testing.assert_allclose(tr.mu[tr.active].sum(axis=-1), 1.0, atol=1e-12)
    assert hashes["kalman"] != hashes["imm"]


def test_earliest_exit_prefers_the_track_about_to_leave_over_the_nearest_slow_one():
    """Track 0 hovers 5 cm from the head, track 1 is 0.35 m off and 0.15 m from the wall flying out at 0.1 m/s:
    nearest-first takes track 0, earliest-exit-first track 1 (there is time for both that way)."""
    env = gym.make_vec(HARD, num_envs=1, vectorization_mode="vector_entry_point")
    obs, _ = env.reset(seed=0)
    chosen = {}
    for order in TARGET_ORDERS:
        agent = VisualServoAgent.from_env(env, target_order=order)
        assert agent.max_episode_steps == (1500 if order != "nearest" else None)
        agent.predict(obs, episode_start=np.ones(1, bool))
        tr = agent.tracker
        tr.active[:] = False
        head = np.array([[0.0, 0.0, -0.02]])
        tr.x[0, 0] = (0.05, 0.0, 0.06, 0.0, 0.0, 0.0)
        tr.x[0, 1] = (0.35, 0.0, 0.06, 0.1, 0.0, 0.0)
        tr.active[0, :2], tr.hits[0, :2] = True, 5
        agent.target[:] = -1
        agent._choose_targets(head)
        chosen[order] = int(agent.target[0])
    assert chosen == {"nearest": 0, "earliest_exit": 1, "value": 1}  # value: the most catches, alike here


def test_on_hard_episodes_the_variant_chooses_other_targets_than_nearest_and_never_switches_mid_strike():
    env = gym.make_vec(HARD, num_envs=6, vectorization_mode="vector_entry_point")
    agent = VisualServoAgent.from_env(env, target_order="earliest_exit")
    obs, _ = env.reset(seed=7)
    start, differs = np.ones(6, bool), 0
    for _ in range(400):
        before, mode = agent.target.copy(), agent.mode.copy()
        a, _ = agent.predict(obs, episode_start=start)
        assert np.isfinite(a).all() and np.abs(a).max() <= 1.0
        striking = (mode != APPROACH) & ~start & (before >= 0)
        striking &= agent.tracker.active[np.arange(6), np.maximum(before, 0)]  # its track still lives
        assert (agent.target[striking] == before[striking]).all()
        tr = agent.tracker
        head = head_position(agent.model, agent.decode(np.asarray(obs, np.float64))["q"])
        dist = np.where(tr.active & (tr.hits >= 2), np.linalg.norm(tr.x[..., :3] - head[:, None], axis=-1), np.inf)
        differs += int(((agent.target >= 0) & (dist.argmin(axis=1) != agent.target)).sum())
        obs, _, te, trunc, _ = env.step(a)
        start = te | trunc
    assert differs > 0


def test_unknown_order_is_refused_and_the_cli_runs_the_variant(tmp_path, capsys):
    with pytest.raises(ValueError, match="target_order must be one of"):
        VisualServoAgent.from_env(gym.make(HARD), target_order="fastest")
    with pytest.raises(ValueError, match="tracker must be one of"):
        VisualServoAgent.from_env(gym.make(HARD), tracker="ekf")
    (spec,) = parse_agents("servo:earliest_exit")
    assert (spec.name, spec.kind, spec.options) == ("servo:earliest_exit", "servo", {"target_order": "earliest_exit"})
    out = tmp_path / "r"
    rc = evaluate.main(["--agents", "servo,servo:earliest_exit,servo:imm+earliest_exit", "--env", HARD, "--episodes",
                        "2", "--seed", "10000", "--out", str(out), "--no-progress"])
    assert rc == 0, capsys.readouterr().err
    rows = json.loads((out / "report.json").read_text())["results"]
    assert [(r["agent"], r["algo"], r["episodes"]) for r in rows] == [("servo", "servo", 2),
                                                                     ("servo:earliest_exit", "servo", 2),
                                                                     ("servo:earliest_exit+imm", "servo", 2)]
    assert evaluate.main(["--agents", "servo:fastest", "--episodes", "1", "--out", str(tmp_path / "x"),
                          "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"unknown {ALL_SERVO_OPTIONS} 'fastest' in 'servo:fastest'" in err
    assert all(word in err for word in ("target_order", "tracker", "delay", "search", "triangulation", "screen"))


@pytest.mark.parametrize("text,name,options", [
    ("servo:imm", "servo:imm", {"tracker": "imm"}),
    ("servo:earliest_exit+imm", "servo:earliest_exit+imm", {"target_order": "earliest_exit", "tracker": "imm"}),
    ("servo:imm+earliest_exit", "servo:earliest_exit+imm", {"target_order": "earliest_exit", "tracker": "imm"}),
    ("servo:nearest+kalman", "servo:nearest+kalman", {"target_order": "nearest", "tracker": "kalman"}),
    ("oracle:nearest", "oracle:nearest", {"order": "nearest"}),
    ("servo:predict", "servo:predict", {"delay": "predict"}),
    ("servo:predict+imm+earliest_exit", "servo:earliest_exit+imm+predict",
     {"target_order": "earliest_exit", "tracker": "imm", "delay": "predict"}),
])
def test_servo_option_strings_parse_to_the_agents_keywords(text, name, options):
    (spec,) = parse_agents(text)
    assert (spec.name, spec.kind, spec.options) == (name, text.partition(":")[0], options)


ALL_SERVO_OPTIONS = ("servo target order or servo tracker or servo delay handling or servo search or servo "
                     "triangulation or servo screen")


@pytest.mark.parametrize("text,message", [
    ("servo:ekf", f"unknown {ALL_SERVO_OPTIONS} 'ekf' in 'servo:ekf'"),
    ("servo:imm+", f"unknown {ALL_SERVO_OPTIONS} '' in 'servo:imm+'"),
    ("servo:imm+kalman", "servo tracker given twice in 'servo:imm+kalman' ('imm' and 'kalman')"),
    ("servo:earliest_exit+nearest", "servo target order given twice"),
    ("servo:predict+ignore", "servo delay handling given twice"),
    ("oracle:imm", "unknown oracle order 'imm' in 'oracle:imm'"),
    ("servo:imm,servo:earliest_exit,servo:imm", "agent servo:imm is given twice"),
    ("servo:earliest_exit+imm,servo:imm+earliest_exit", "agent servo:earliest_exit+imm is given twice"),
])
def test_bad_servo_option_strings_are_refused_naming_the_option(text, message):
    with pytest.raises(ConfigError) as exc:
        parse_agents(text)
    assert message in str(exc.value)


def test_the_predicting_servo_sees_where_its_head_was_and_acts_like_the_servo_without_latency():
    # without latency, "predict" is the servo exactly
    small = gym.make_vec(HARD, num_envs=4, vectorization_mode="vector_entry_point")
    assert action_hash(VisualServoAgent.from_env(small, delay="predict"), small, 100, 5) == \
        action_hash(VisualServoAgent.from_env(small), small, 100, 5)
    # 0.2 s late eyes, static insects, no pixel noise: the predicting servo's tracks land on the insects, the
    # servo's own (the picture taken as the present, triangulated from the head now) off by its swim
    kw = dict(num_envs=8, vectorization_mode="vector_entry_point", speed=0.0, climb_speed=0.0, pixel_noise=0.0,
              quantize=False, n_insects=1, arena_half_width=0.15)  # one insect, near the eyes' axis
    errors = {}
    for delay in ("ignore", "predict"):
        env = gym.make_vec("AmphibianHuntLatency-v1", **kw)
        agent = VisualServoAgent.from_env(env, delay=delay)
        assert agent.lag == (10 if delay == "predict" else 0)
        obs, _ = env.reset(seed=3)
        start, worst = np.ones(8, bool), []
        for t in range(40):
            a, _ = agent.predict(obs, episode_start=start)
            if t >= 10:  # tracks confirmed, body swimming
                S = env.unwrapped._batch.S
                tr = agent.tracker
                for b in range(8):
                    for m in np.flatnonzero(tr.active[b] & (tr.hits[b] >= 5)):
                        d = np.linalg.norm(S["pos"][b] - agent.estimate()[b, m, :3], axis=-1)
                        worst.append(d[S["alive"][b].astype(bool)].min())
            obs, _, te, tr_, _ = env.step(a)
            start = te | tr_
        errors[delay] = np.median(worst)
    assert errors["predict"] < 0.5 * errors["ignore"], errors


def test_every_tier_names_a_classical_reference_that_parses_and_is_never_the_oracle():
    from envs.hunt.scenarios import SCENARIOS
    from pipeline.agent_specs import BEST_CLASSICAL

    assert set(BEST_CLASSICAL) == set(SCENARIOS)
    for tier, name in BEST_CLASSICAL.items():
        (spec,) = parse_agents(name)
        assert spec.kind == "servo" and spec.name == name, tier  # written as the report names it
    assert "predict" in BEST_CLASSICAL["latency"]  # the latency tier's reference handles its eyes' delay


def test_exact_triangulation_puts_a_noise_free_track_on_the_insect_where_the_constant_correction_misses():
    """triangulation="exact" (the surface-aware stereo: both pixel rays refracted at the flat surface the servo
    knows from its own depth) lands the first track on a static insect seen without pixel noise; the report's
    constant correction, paraxial, misses off the window's centre."""
    errors = {}
    for tri in ("constant", "exact"):
        errors[tri] = []
        for seed in range(6):
            env = gym.make("AmphibianHuntEasy-v1")  # one static insect, no pixel noise
            agent = VisualServoAgent.from_env(env, triangulation=tri)
            obs, _ = env.reset(seed=seed)
            agent.predict(obs, episode_start=np.array([True]))
            k = np.flatnonzero(agent.tracker.active[0])[0]
            errors[tri].append(np.linalg.norm(agent.tracker.x[0, k, :3] - env.unwrapped._batch.S["pos"][0, 0]))
    assert max(errors["exact"]) < 1e-6
    assert np.median(errors["constant"]) > 0.02, errors
    with pytest.raises(ValueError, match="triangulation must be one of"):
        VisualServoAgent.from_env(gym.make(HARD), triangulation="paraxial")
    (spec,) = parse_agents("servo:exact+imm")
    assert spec.name == "servo:imm+exact" and spec.options == {"tracker": "imm", "triangulation": "exact"}

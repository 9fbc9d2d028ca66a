"""The classical visual-servo hunter."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401
from agents import ServoGains, VisualServoAgent
from agents.servo import APPROACH
from agents.tracking import InsectTracker
from envs.hunt import HuntingEnv, HuntingVectorEnv
from envs.hunt.layout import N_DOF, obs_size


def run(env, agent, steps, seed, record=None):
    obs, _ = env.reset(seed=seed)
    start = True
    info = {}
    for _ in range(steps):
        action, _ = agent.predict(obs, episode_start=np.array([start]))
        assert np.isfinite(action).all() and np.abs(action).max() <= 1.0
        if record is not None:
            record(agent, obs)
        obs, _, term, trunc, info = env.step(action)
        start = False
        if term or trunc:
            break
    return info


def test_image_error_of_a_static_target_decays_exponentially():
    env = HuntingEnv("easy")
    gains = dataclasses.replace(ServoGains.from_yaml(), strike_tolerance=0.0)  # servo only, never strike
    agent = VisualServoAgent.from_env(env, gains)
    errors = []

    def record(a, obs):
        d = a.decode(obs[None])
        vis = d["visible"][0]
        if vis[0]:
            uv = d["uv"][0, 0]
            errors.append(np.hypot(0.5 * (uv[0] + uv[2]) - a.c, 0.5 * (uv[1] + uv[3]) - a.c) / a.f)

    run(env, agent, 150, seed=3, record=record)
    e = np.array(errors)
    assert e[0] > 0.05 and e[-1] < 2e-3  # centred: from > 3 deg off axis to < 0.1 deg
    mid = (e < 0.5 * e[0]) & (e > 5e-3)
    t = np.flatnonzero(mid)
    slope, intercept = np.polyfit(t, np.log(e[mid]), 1)
    fit = np.exp(intercept + slope * t)
    assert slope < -0.05  # decays at > 5 % per frame
    assert np.abs(np.log(e[mid] / fit)).max() < 0.7  # and does so exponentially (log-linear)


@pytest.mark.parametrize("accel_noise,tol", [(0.5, 0.01), (0.05, 0.004)])
def test_tracker_converges_on_a_constant_velocity_insect(accel_noise, tol):
    """The servo's filter (0.5 m/s^2 process noise, agile) and a stiffer one (0.05): velocity error
    averaged over the last second below tol m/s, position error below the 5 mm measurement noise."""
    rng = np.random.default_rng(0)
    tr = InsectTracker(1, 4, 0.02, accel_noise=accel_noise)
    p0, v = np.array([0.1, -0.05, 0.06]), np.array([0.05, -0.03, 0.01])
    vel_err, first_err = [], None
    for k in range(150):
        z = p0 + v * 0.02 * k + rng.normal(0, [0.002, 0.002, 0.005])
        tr.predict()
        tr.update(z[None, None, :], np.array([[True]]), np.array([[[0.002, 0.002, 0.005]]]))
        m = int(np.flatnonzero(tr.active[0])[0])
        vel_err.append(tr.x[0, m, 3:] - v)
        if k == 5:
            first_err = np.linalg.norm(vel_err[-1])
    assert tr.active[0].sum() == 1
    late = np.linalg.norm(np.mean(vel_err[-50:], axis=0))
    assert late < tol < first_err  # it converged, from an error larger than the tolerance
    assert np.linalg.norm(tr.x[0, m, :3] - (p0 + v * 0.02 * 149)) < 0.005


def test_tracker_keeps_two_insects_apart_and_drops_a_vanished_one():
    tr = InsectTracker(1, 4, 0.02, max_misses=3)
    a, b = np.array([0.0, 0.0, 0.05]), np.array([0.05, 0.0, 0.05])
    for _ in range(10):
        tr.predict()
        tr.update(np.array([[b, a]]), np.array([[True, True]]), np.full((1, 2, 3), 0.002))
    assert tr.active[0].sum() == 2
    for _ in range(5):  # only a is seen from now on
        tr.predict()
        tr.update(np.array([[a, a]]), np.array([[True, False]]), np.full((1, 2, 3), 0.002))
    m = np.flatnonzero(tr.active[0])
    assert len(m) == 1 and np.linalg.norm(tr.x[0, m[0], :3] - a) < 1e-3


def test_interception_catches_a_moving_insect():
    env = HuntingEnv("standard", n_insects=(1, 1), speed=(0.08, 0.08), pixel_noise=0.0, quantize=False)
    agent = VisualServoAgent.from_env(env)
    caught = [run(env, agent, 1000, seed=s)["captures"] for s in range(5)]
    assert caught == [1] * 5


def test_it_never_outputs_nan_or_exceeds_the_actuator_limits():
    env = HuntingVectorEnv(16, scenario="hard", max_episode_steps=200)
    agent = VisualServoAgent.from_env(env)
    obs, _ = env.reset(seed=7)
    start = np.ones(16, bool)
    for _ in range(250):
        a, _ = agent.predict(obs, episode_start=start)
        assert a.shape == (16, N_DOF) and np.isfinite(a).all() and np.abs(a).max() <= 1.0
        obs, _, te, tr, _ = env.step(a)
        start = te | tr
    rng = np.random.default_rng(0)  # and on arbitrary in-range observations
    junk = rng.uniform(-1, 1, (64, obs.shape[1])).astype(np.float32)
    a, _ = VisualServoAgent.from_env(env).predict(junk)
    assert np.isfinite(a).all() and np.abs(a).max() <= 1.0


def test_from_env_single_wrapped_and_vector_and_bad_input():
    wrapped = gym.make("AmphibianHuntEasy-v1")
    agent = VisualServoAgent.from_env(wrapped)
    obs, _ = wrapped.reset(seed=0)
    a, state = agent.predict(obs)
    assert a.shape == (N_DOF,) and state is None and agent.mode[0] == APPROACH
    vec = gym.make_vec("AmphibianHuntEasy-v1", num_envs=3, vectorization_mode="vector_entry_point")
    assert VisualServoAgent.from_env(vec).n_envs == 3
    with pytest.raises(ValueError, match="obs_mode='features'"):
        VisualServoAgent.from_env(HuntingEnv("easy", obs_mode="state"))
    with pytest.raises(ValueError, match="action_mode must be 'torque'"):
        VisualServoAgent.from_env(HuntingEnv("easy", action_mode="velocity"))
    with pytest.raises(ValueError, match=f"obs must have {obs_size('features', 8)} features"):
        agent.predict(np.zeros(10))


def test_gains_come_from_the_one_yaml_and_a_partial_or_unknown_file_is_refused(tmp_path):
    import yaml

    from agents.servo import CONFIG

    data = yaml.safe_load(CONFIG.read_text())
    assert dataclasses.asdict(ServoGains.from_yaml()) == data
    partial = tmp_path / "partial.yaml"
    partial.write_text(yaml.safe_dump({k: v for k, v in data.items() if k != "ibvs_gain"}))
    with pytest.raises(ValueError, match="ibvs_gain.*missing"):
        ServoGains.from_yaml(partial)
    extra = tmp_path / "extra.yaml"
    extra.write_text(yaml.safe_dump({**data, "ibvs_gian": 1.0}))
    with pytest.raises(ValueError, match="unknown servo gain"):
        ServoGains.from_yaml(extra)

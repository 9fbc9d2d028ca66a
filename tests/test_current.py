"""The current tier: moving water pushes the body through its drag (`envs.world.current`)."""

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401
from envs.creature import Q_REST, CreatureModel
from envs.world import WorldParams
from envs.world.current import EDDY_BAND, N_EDDIES, SURGE_ONSET, SURGE_RAMP, current_at, spawn_current


def test_the_surge_starts_at_its_onset_and_flows_level_at_its_speed():
    w = WorldParams(current_surge=0.3)
    for seed in range(20):
        c = spawn_current(np.random.default_rng(seed), w)
        onset = c[0, 3]
        assert SURGE_ONSET[0] <= onset <= SURGE_ONSET[1]
        (before, half, full, later), accel = current_at(c, onset + np.array([0.0, 0.5, 1.0, 5.0]) * SURGE_RAMP)
        assert np.array_equal(before, np.zeros(3))
        np.testing.assert_allclose(np.linalg.norm([half, full], axis=1), [0.15, 0.3], rtol=1e-12)
        assert full[2] == 0.0 and np.array_equal(later, full)  # steady, level
        np.testing.assert_allclose(np.linalg.norm(accel[1]), 0.3 * np.pi / 2 / SURGE_RAMP, rtol=1e-12)
        assert np.array_equal(accel[[0, 3]], np.zeros((2, 3)))


def test_the_swing_is_an_orbit_of_its_speed_and_period_in_a_vertical_plane():
    w = WorldParams(current_swing=0.15, current_period=2.0)
    c = spawn_current(np.random.default_rng(3), w)
    t = np.linspace(0.0, 4.0, 401)
    u = current_at(c, t)[0]
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 0.15, rtol=1e-12)  # a circle: constant speed
    np.testing.assert_allclose(current_at(c, t + 2.0)[0], u, atol=1e-12)  # the swell's period
    horizontal = u[:, :2] / np.maximum(np.linalg.norm(u[:, :2], axis=1, keepdims=True), 1e-12)
    along = horizontal[np.linalg.norm(u[:, :2], axis=1) > 0.05]
    assert np.abs(np.abs(along @ along[0]) - 1.0).max() < 1e-9  # one horizontal direction: a vertical plane
    assert u[:, 2].max() > 0.14 and u[:, 2].min() < -0.14  # up and down


def test_the_eddies_have_their_rms_per_component_in_their_band():
    """Over many episodes the eddies' mean square per component is current_eddies^2 (one episode's four
    sinusoids scatter around it); each component's spectrum sits in EDDY_BAND."""
    w = WorldParams(current_eddies=0.05)
    t = np.arange(0.0, 200.0, 0.02)
    ms = []
    for seed in range(60):
        c = spawn_current(np.random.default_rng(seed), w)
        assert np.all((c[2:, 6] >= 2 * np.pi * EDDY_BAND[0]) & (c[2:, 6] <= 2 * np.pi * EDDY_BAND[1]))
        u = current_at(c, t)[0]  # (the surge and the swing are off)
        ms.append((u**2).mean(axis=0))
    np.testing.assert_allclose(np.mean(ms, axis=0), 0.05**2, rtol=0.2)
    assert np.count_nonzero(np.abs(c[2:, :3]).sum(axis=1)) == N_EDDIES  # every eddy has an amplitude


def test_the_waters_acceleration_is_the_derivative_of_its_velocity():
    c = spawn_current(np.random.default_rng(4), WorldParams(current_surge=0.3, current_swing=0.15,
                                                             current_eddies=0.05))
    t = np.linspace(0.0, 12.0, 1201)
    u, a = current_at(c, t)
    h = 1e-6
    np.testing.assert_allclose(a, (current_at(c, t + h)[0] - current_at(c, t - h)[0]) / (2 * h), atol=1e-6)
    assert np.abs(a).max() > 0.3  # m/s^2: the swing alone is 0.15 x pi


def test_still_water_draws_nothing_and_a_bad_current_names_its_parameter():
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    assert not spawn_current(rng, WorldParams()).any() and rng.bit_generator.state == state
    for name, bad in (("current_surge", -0.1), ("current_swing", 2.0), ("current_eddies", float("nan")),
                      ("current_period", 0.1)):
        with pytest.raises(ValueError, match=f"WorldParams.{name}"):
            WorldParams(**{name: bad})


def test_the_drag_acts_on_the_velocity_relative_to_the_water():
    """Galilean: a body at rest in water flowing at u feels what a body translating at -u feels in still
    water (the translation coordinates carry no joint damping and no Coriolis term); zero flow is still
    water exactly."""
    m = CreatureModel()
    rng = np.random.default_rng(5)
    q = np.tile(Q_REST, (16, 1))
    q[:, 3:] += rng.uniform(-0.2, 0.2, (16, 4))
    pos, jac = m.mass_points(q)
    u = rng.uniform(-0.4, 0.4, (16, 3))
    qd = np.zeros((16, 7))
    qd[:, :3] = np.linalg.solve(jac[:, 0, :, :3], -u[..., None])[..., 0]  # the translation moving the body at -u
    np.testing.assert_allclose(np.einsum("bmik,bk->bmi", jac, qd), -u[:, None, :].repeat(jac.shape[1], 1),
                               atol=1e-12)  # ... and every mass point with it
    tau = rng.uniform(-0.1, 0.1, (16, 7))
    np.testing.assert_allclose(m.forward_dynamics_wet(q, np.zeros((16, 7)), tau, flow=u),
                               m.forward_dynamics_wet(q, qd, tau), rtol=1e-9, atol=1e-9)
    assert np.array_equal(m.forward_dynamics_wet(q, qd, tau, flow=np.zeros(3)), m.forward_dynamics_wet(q, qd, tau))
    assert not np.allclose(m.forward_dynamics_wet(q, qd, tau, flow=u), m.forward_dynamics_wet(q, qd, tau))
    with pytest.raises(ValueError, match="flow"):
        m.step(q, qd, tau, flow=np.zeros(2))
    with pytest.raises(ValueError, match="flow needs water"):
        m.step(q, qd, tau, water=False, flow=u)


def test_a_limp_body_drifts_downstream_with_the_surge():
    """Zero torques: once the surge starts, the body moves along it (and not before, apart from the
    swing's and eddies' to-and-fro, off here)."""
    env = gym.make("AmphibianHuntCurrent-v1", severity=1.0, current_swing=0.0, current_eddies=0.0, latency=0.0)
    env.reset(seed=2)
    s = env.unwrapped.state
    surge, onset = s["current"][0, :2].copy(), s["current"][0, 3]
    dt = env.unwrapped.config.control_dt
    model = CreatureModel(env.unwrapped.config.creature)
    xy = []
    for _ in range(int((onset + 3.0) / dt)):
        env.step(np.zeros(7, np.float32))
        xy.append(model.mass_points(env.unwrapped.state["q"])[0][0, :2])  # the body's world position
    xy = np.array(xy)
    k = int(onset / dt)
    direction = surge / np.linalg.norm(surge)
    drift = (xy[-1] - xy[k]) @ direction
    assert drift > 0.1  # m in 3 s of a 0.3 m/s surge
    assert abs((xy[k - 1] - xy[0]) @ direction) < 0.02


def test_a_limp_body_swings_with_the_water_through_its_pressure_force():
    """In the swing alone the water's acceleration carries a limp body along: started with the water's
    velocity, over a quarter period its horizontal velocity changes by (1 + C_a) rho V / (the translating
    mass + C_a rho V) = 0.95 of the water's change (drag has almost no relative speed to act on; without
    the pressure force the body would not follow at all)."""
    env = gym.make("AmphibianHuntCurrent-v1", severity=1.0, current_surge=0.0, current_eddies=0.0, latency=0.0)
    env.reset(seed=1)
    c = env.unwrapped.state["current"].copy()
    dt = env.unwrapped.config.control_dt
    model = CreatureModel(env.unwrapped.config.creature)
    along = np.append(c[1, :2] / np.linalg.norm(c[1, :2]), 0.0)
    s = env.unwrapped.state  # start the body moving with the water, so that the drag has nothing to act on
    jac = model.mass_points(s["q"])[1][0]
    s["qd"][:3] = np.linalg.solve(jac[:, :3], current_at(c, 0.0)[0])
    np.testing.assert_allclose(jac @ env.unwrapped.state["qd"], current_at(c, 0.0)[0], atol=1e-12)
    body, water = [], []
    for k in range(26):  # 0.5 s, a quarter of the 2 s swell
        s = env.unwrapped.state
        body.append(model.mass_points(s["q"])[1][0] @ s["qd"] @ along)  # the body centre's velocity along
        water.append(current_at(c, k * dt)[0] @ along)
        env.step(np.zeros(7, np.float32))
    dv, du = np.array(body) - body[0], np.array(water) - water[0]
    assert np.abs(du).max() > 0.05
    ratio = (dv @ du) / (du @ du)
    assert 0.9 < ratio < 1.0, ratio  # 0.948 = 0.1429 / 0.1506 kg
    assert np.abs(env.unwrapped.state["tau_water"]).max() > 0.0


def test_the_rendered_scene_draws_the_current():
    colour = np.array([120, 220, 255])
    frames = {}
    for env_id in ("AmphibianHuntCurrent-v1", "AmphibianHuntHard-v1"):
        env = gym.make(env_id, render_mode="rgb_array")
        env.reset(seed=0)
        env.step(np.zeros(7, np.float32))
        frames[env_id] = (env.render() == colour).all(axis=-1).sum()
    assert frames["AmphibianHuntCurrent-v1"] > 20 and frames["AmphibianHuntHard-v1"] == 0


def test_no_agent_catches_more_than_the_still_water_bound_in_the_current():
    """The bound plans a still-water body; the current can push the body, so this is measured, not implied:
    on these episodes the privileged oracle, which gains most from any push, stays under it in each one."""
    from episodes import first_episode_captures

    from agents import OracleAgent
    from envs.hunt import HuntingVectorEnv
    from pipeline.bounds import episode_bounds

    env = HuntingVectorEnv(12, scenario="current", max_episode_steps=1500)
    agent = OracleAgent.from_env(env)
    obs, _ = env.reset(seed=10000)
    best = episode_bounds(env, "AmphibianHuntCurrent-v1")[:, 1]
    captures = first_episode_captures(env, agent, obs, 1500)
    assert (captures <= best).all(), (captures, best)
    assert captures.sum() > 0

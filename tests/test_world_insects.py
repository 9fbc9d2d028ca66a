import numpy as np
import pytest

from envs.creature import CreatureModel
from envs.world import (
    EyeParams,
    WorldParams,
    capture,
    creature_params_for,
    head_position,
    measure,
    move,
    optical_flow,
    reach_pose,
    spawn,
)

W = WorldParams(n_insects=(1, 5), max_insects=6, speed=(0.05, 0.2), climb_speed=0.02)


def test_same_seed_same_insects_and_different_seeds_differ():
    a = spawn(np.random.default_rng(7), W, 16)
    b = spawn(np.random.default_rng(7), W, 16)
    c = spawn(np.random.default_rng(8), W, 16)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a.pos, c.pos)


def test_spawn_respects_counts_bounds_and_speeds():
    s = spawn(np.random.default_rng(0), W, 500)
    assert ((s.n_spawned >= 1) & (s.n_spawned <= 5)).all()
    assert set(np.unique(s.n_spawned)) == {1, 2, 3, 4, 5}
    np.testing.assert_array_equal(s.alive.sum(axis=1), s.n_spawned)
    live = s.pos[s.alive]
    assert (np.abs(live[:, :2]) <= W.arena_half_width).all()
    assert ((live[:, 2] >= 0.02) & (live[:, 2] <= 0.10)).all()
    speed = np.linalg.norm(s.vel[s.alive][:, :2], axis=-1)
    assert ((speed >= 0.05) & (speed <= 0.2)).all()
    assert (s.pos[~s.alive] == 0).all()
    static = spawn(np.random.default_rng(0), WorldParams(), 10)
    assert (static.vel == 0).all()


def test_constant_velocity_flight_and_walls():
    s = spawn(np.random.default_rng(1), W.replace(climb_speed=0.0), 64)
    p0 = s.pos.copy()
    s1, lost = move(s, 0.02, W)
    np.testing.assert_allclose(s1.pos[s.alive], (p0 + 0.02 * s.vel)[s.alive], atol=1e-15)
    assert not lost.any()
    for _ in range(2000):  # 40 s: every insect meets walls
        s1, lost = move(s1, 0.02, W)
        assert not lost.any()
        live = s1.pos[s1.alive]
        assert (np.abs(live[:, :2]) <= W.arena_half_width + 1e-12).all()
    leave = W.replace(boundary="leave")
    s2, total = s, 0
    for _ in range(2000):
        s2, lost = move(s2, 0.02, leave)
        total += lost.sum()
    assert total == s.alive.sum() and not s2.alive.any()  # all eventually fly out and are lost


def test_capture_along_the_whole_strike_segment():
    s = spawn(np.random.default_rng(2), WorldParams(n_insects=(1, 1), max_insects=2), 3)
    target = s.pos[:, 0, :]
    start = target - np.array([0.0, 0.0, 0.08])
    through = target + np.array([0.0, 0.0, 0.08])  # 16 cm in one step: passes through, never samples it
    miss = target + np.array([0.0, 0.02, 0.08])
    _, caught = capture(s, start, through, 0.02, WorldParams())
    assert caught[:, 0].all() and not caught[:, 1].any()
    s2, caught = capture(s, start + [0.0, 0.02, 0.0], miss, 0.02, WorldParams())
    assert not caught.any() and s2.alive[:, 0].all()
    s3, caught = capture(s, target + [0.009, 0, 0], target + [0.009, 0, 0], 0.02, WorldParams())
    assert caught[:, 0].all() and not s3.alive[:, 0].any()


def test_every_spawned_insect_is_within_tongue_reach():
    world = WorldParams(n_insects=(8, 8), max_insects=8)
    model = CreatureModel(creature_params_for(world))
    s = spawn(np.random.default_rng(3), world, 2000)
    a, (zlo, zhi) = world.arena_half_width, world.insect_height
    corners = np.array([[a, a, zhi], [-a, a, zlo], [a, -a, zhi], [-a, -a, zlo], [0, 0, zhi]])
    pts = np.concatenate([s.pos[s.alive], corners])
    q, ok = reach_pose(model, pts)
    assert ok.all()
    np.testing.assert_allclose(model.tip_position(q), pts, atol=1e-12)
    assert (q[:, 0] <= world.body_depth[1]).all() and (head_position(model, q)[:, 2] < 0).all()


def test_optical_flow_is_constant_for_motion_parallel_to_the_image_plane():
    """Assumption 8: static eye, no refraction, constant-velocity insect at constant height."""
    world = WorldParams(refraction=False, speed=(0.1, 0.1), max_insects=3, n_insects=(3, 3))
    eye = EyeParams()
    rng = np.random.default_rng(4)
    s = spawn(rng, world, 4)
    head = np.tile([0.0, 0.0, -0.10], (4, 1))
    prev = measure(rng, head, s, world, eye)
    flows = []
    for _ in range(10):
        s, _ = move(s, 0.02, world.replace(arena_half_width=10.0))  # no walls in the way
        now = measure(rng, head, s, world, eye)
        flow, valid = optical_flow(prev, now, 0.02)
        flows.append(flow[valid])
        prev = now
    flows = np.array(flows)
    assert flows.shape[1] > 0
    np.testing.assert_allclose(flows, np.broadcast_to(flows[0], flows.shape), atol=1e-9)
    assert np.abs(flows).max() > 1.0  # they do move in the image


def test_measurement_noise_and_quantization():
    world = WorldParams(n_insects=(4, 4), max_insects=4)
    s = spawn(np.random.default_rng(5), world, 8)
    head = np.tile([0.0, 0.0, -0.05], (8, 1))
    clean = measure(np.random.default_rng(0), head, s, world, EyeParams())
    noisy = measure(np.random.default_rng(0), head, s, world, EyeParams(pixel_noise=0.5))
    again = measure(np.random.default_rng(0), head, s, world, EyeParams(pixel_noise=0.5))
    np.testing.assert_array_equal(noisy.uv, again.uv)
    d = (noisy.uv - clean.uv)[clean.visible & noisy.visible]
    assert 0.3 < d.std() < 0.7
    q = measure(np.random.default_rng(0), head, s, world, EyeParams(quantize=True))
    frac = q.uv[q.visible] - np.floor(q.uv[q.visible])
    np.testing.assert_allclose(frac, 0.5)
    assert np.abs(q.uv - clean.uv)[q.visible].max() <= 0.5


def test_visibility():
    world = WorldParams(n_insects=(2, 2), max_insects=3)
    s = spawn(np.random.default_rng(6), world, 5)
    head = np.tile([0.0, 0.0, -0.05], (5, 1))
    m = measure(np.random.default_rng(0), head, s, world, EyeParams())
    assert m.visible[:, :2].all() and not m.visible[:, 2].any()  # Snell's window fits in a 110 deg eye
    narrow = measure(np.random.default_rng(0), head, s, world, EyeParams(fov_deg=20.0))
    assert narrow.visible.sum() < m.visible.sum()
    assert (narrow.uv[~narrow.visible] == 0).all()


@pytest.mark.parametrize("kwargs,name", [
    ({"capture_radius": -0.01}, "capture_radius"), ({"n_insects": (1, 9), "max_insects": 8}, "n_insects"),
    ({"speed": (-0.1, 0.1)}, "speed"), ({"boundary": "wrap"}, "boundary"),
    ({"insect_height": (-0.01, 0.1)}, "insect_height"), ({"body_depth": (-0.3, 0.1)}, "body_depth"),
])
def test_bad_world_params_name_the_field(kwargs, name):
    with pytest.raises(ValueError, match=f"WorldParams.{name}"):
        WorldParams(**kwargs)


@pytest.mark.parametrize("kwargs,name", [
    ({"baseline": 0.0}, "baseline"), ({"pixel_noise": -0.1}, "pixel_noise"), ({"fov_deg": 180.0}, "fov_deg"),
    ({"image_size": 4}, "image_size"),
])
def test_bad_eye_params_name_the_field(kwargs, name):
    with pytest.raises(ValueError, match=f"EyeParams.{name}"):
        EyeParams(**kwargs)


def test_bad_call_arguments():
    s = spawn(np.random.default_rng(0), W, 2)
    with pytest.raises(ValueError, match="rng"):
        spawn(np.random.RandomState(0), W, 2)
    with pytest.raises(ValueError, match="head"):
        measure(np.random.default_rng(0), np.zeros((3, 3)), s, W, EyeParams())
    with pytest.raises(ValueError, match="dt"):
        move(s, -0.02, W)


ERRATIC = WorldParams(n_insects=8, max_insects=8, arena_half_width=10.0, insect_height=(0.03, 10.0),
                      flight_sigma=0.1, flight_sigma_z=0.04, flight_rate=4.0)


def test_erratic_velocity_is_an_ornstein_uhlenbeck_process_with_its_time_constant_and_spread():
    """Erratic flight (the ladder's erratic tier): each velocity component's autocorrelation decays as
    exp(-flight_rate t) and its stationary standard deviation is flight_sigma (flight_sigma_z vertically).
    A 10 m arena and a 10 m height band keep bounces out of the statistics."""
    rng = np.random.default_rng(4)
    s = spawn(rng, ERRATIC, 100)
    dt, burn, steps = 0.02, 100, 1500  # 2 s of burn-in: 8 time constants
    vel = np.empty((steps, 100, 8, 3))
    for t in range(burn + steps):
        s, lost = move(s, dt, ERRATIC, rng)
        assert not lost.any()
        if t >= burn:
            vel[t - burn] = s.vel
    np.testing.assert_allclose(vel[..., :2].std(), 0.1, rtol=0.03)
    np.testing.assert_allclose(vel[..., 2].std(), 0.04, rtol=0.03)
    for lag_s in (0.1, 0.25, 0.5):
        lag = round(lag_s / dt)
        rho = (vel[:-lag] * vel[lag:]).mean(axis=(0, 1, 2)) / (vel ** 2).mean(axis=(0, 1, 2))
        np.testing.assert_allclose(rho, np.exp(-4.0 * lag_s), atol=0.03)


def test_erratic_flight_without_noise_relaxes_exactly_and_needs_a_generator():
    calm = ERRATIC.replace(flight_sigma=0.0, flight_sigma_z=0.0)
    s = spawn(np.random.default_rng(0), calm.replace(speed=(0.05, 0.1), climb_speed=0.02), 4)
    v0 = s.vel.copy()
    s1, _ = move(s, 0.02, calm, np.random.default_rng(1))
    np.testing.assert_allclose(s1.vel, v0 * np.exp(-4.0 * 0.02), rtol=1e-15)
    np.testing.assert_allclose(s1.pos, s.pos + 0.02 * v0, atol=1e-15)  # straight within the step
    with pytest.raises(ValueError, match="rng must be a numpy Generator .* for erratic flight"):
        move(s, 0.02, calm)
    a = move(s, 0.02, ERRATIC, [np.random.default_rng(i) for i in range(4)])[0]
    b = move(s, 0.02, ERRATIC, [np.random.default_rng(i) for i in range(4)])[0]
    np.testing.assert_array_equal(a.vel, b.vel)  # one Generator per env: reproducible
    assert not np.array_equal(a.vel, s1.vel)


@pytest.mark.parametrize("field, value, match", [
    ("flight_sigma", -0.1, r"flight_sigma must be in \[0, 2\] m/s"),
    ("flight_sigma_z", 3.0, r"flight_sigma_z must be in \[0, 2\] m/s"),
    ("flight_rate", 1e4, r"flight_rate must be in \[0, 100\] /s"),
    ("flight_rate", float("nan"), "flight_rate must be a finite number"),
])
def test_erratic_flight_parameters_are_checked(field, value, match):
    with pytest.raises(ValueError, match=match):
        WorldParams(**{field: value})


def test_a_catch_with_a_stick_speed_needs_a_head_on_impact():
    from envs.world.insects import Adhesion, capture_segment, impact_speed

    pos, vel = np.array([[0.0, 0.0, 0.1]]), np.zeros((1, 3))
    # a tip through the insect's centre in 10 ms (2 m/s), the same path in 100 ms (0.2 m/s), and a fast pass
    # at 9 mm of the centre, inside the 10 mm capture sphere but nearly tangent to it
    fast, slow = (0.0, 0.01), (0.0, 0.1)
    head_on = (np.array([0.0, 0.0, 0.09]), np.array([0.0, 0.0, 0.11]))
    glancing = (np.array([0.009, 0.0, 0.09]), np.array([0.009, 0.0, 0.11]))
    assert impact_speed(vel[0], *fast, *head_on, 0.0, 0.01) == pytest.approx(2.0)
    assert impact_speed(vel[0], *fast, *glancing, 0.009, 0.01) == pytest.approx(2.0 * np.sqrt(1 - 0.81))
    for (t, path), stick, caught in (((fast, head_on), 1.0, True), ((slow, head_on), 1.0, False),
                                     ((fast, glancing), 1.0, False), ((slow, head_on), 0.0, True),
                                     ((fast, glancing), 0.0, True)):
        alive, marks = np.ones(1, dtype=bool), np.zeros(1, dtype=bool)
        got = capture_segment(pos, vel, alive, *t, *path, Adhesion(0.01, stick, 0.0), np.zeros(1), marks)
        assert got == int(caught)
        assert alive[0] != caught and marks[0] == caught
    # the insect's own velocity counts: one flying with the tip at 2 m/s is not struck at all
    alive = np.ones(1, dtype=bool)
    assert capture_segment(pos, np.array([[0.0, 0.0, 2.0]]), alive, *fast, *head_on, Adhesion(0.01, 1.0, 0.0),
                           np.zeros(1), np.zeros(1, dtype=bool)) == 0


def test_with_a_stick_time_the_tip_must_stay_on_the_insect_it_struck():
    from envs.world.insects import Adhesion, capture_segment

    pos, vel, r = np.array([[0.0, 0.0, 0.1]]), np.zeros((1, 3)), 0.01
    strike = (0.0, 0.005, np.array([0.0, 0.0, 0.09]), np.array([0.0, 0.0, 0.1]))  # 2 m/s onto the centre
    on = np.array([0.0, 0.0, 0.1])
    for after, caught in (([(on, 0.005)] * 4, True),  # it stays 20 ms on the insect: held
                          ([(on, 0.005)] * 2, False),  # 10 ms, then nothing more yet: still held, not caught
                          ([(np.array([0.0, 0.0, 0.115]), 0.005)] * 4, False)):
        alive, marks, bond = np.ones(1, dtype=bool), np.zeros(1, dtype=bool), np.zeros(1)
        assert capture_segment(pos, vel, alive, *strike, Adhesion(r, 1.0, 0.02), bond, marks) == 0 and bond[0] > 0
        t, tip = strike[1], strike[3]
        for nxt, dt in after:
            capture_segment(pos, vel, alive, t, t + dt, tip, nxt, Adhesion(r, 1.0, 0.02), bond, marks)
            t, tip = t + dt, nxt
        assert marks[0] == caught and alive[0] != caught
    # the third: it went on through and out (15 mm past the centre), so the bond broke
    assert bond[0] == 0.0


def test_a_stick_speed_past_any_strike_leaves_every_insect_free():
    import gymnasium as gym

    import envs  # noqa: F401
    from pipeline.agent_specs import make_agent, parse_agents

    caught = {}
    for stick in (0.0, 10.0):
        env = gym.make_vec("AmphibianHuntEasy-v2", num_envs=8, vectorization_mode="vector_entry_point",
                           autoreset_mode=gym.vector.AutoresetMode.DISABLED, stick_speed=stick)
        agent = make_agent(parse_agents("oracle")[0], env, 0, "AmphibianHuntEasy-v2")
        obs, _ = env.reset(seed=0)
        for _ in range(500):  # easy's time limit; each env's one episode
            obs, _, _, _, info = env.step(agent.predict(obs)[0])
        caught[stick] = int(info["captures"].sum())
    assert caught[0.0] >= 7 and caught[10.0] == 0
    with pytest.raises(ValueError, match="stick_speed must be in"):
        gym.make("AmphibianHuntEasy-v2", stick_speed=-1.0)

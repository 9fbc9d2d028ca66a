"""obs_mode="measurements": what the eyes measure, per eye and per detection, in an order that leaks nothing,
with a history of frames."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import envs  # noqa: F401
from envs.hunt import HuntingEnv, layout
from envs.hunt.layout import EYES, MEAS_FRAMES, N_DOF, SLOT_MEASUREMENT, meas_frame_size, obs_size
from envs.world import eye_positions, head_position, project
from envs.world.measure import EyeSight, Scene, Sight, measure_eyes_one, measure_one
from envs.world.optics import eye_record

MODE = {"obs_mode": "measurements"}
INSECT_FIELDS = ("pos", "vel", "alive", "uv", "vis", "flow", "dist", "alarm", "flee")  # per-slot state


def decode(env, obs):
    """The rows (B, size) or one row of ``env``'s measurements observation, decoded (`layout.decode_measurements`)."""
    u = env.unwrapped
    body = u._batch.body[0]
    return layout.decode_measurements(np.atleast_2d(obs), u.config.world.max_insects, u.config.eye.resolution,
                                      body["q_lower"], body["q_upper"], np.asarray(u.config.velocity_limit))


def frames(obs, K):
    """One row's frames as (MEAS_FRAMES, EYES, K, SLOT_MEASUREMENT), newest first."""
    return obs[:MEAS_FRAMES * meas_frame_size(K)].reshape(MEAS_FRAMES, EYES, K, SLOT_MEASUREMENT)


@pytest.mark.parametrize("env_id", ["AmphibianHunt-v2", "AmphibianHuntErratic-v2"])
def test_the_measurements_mode_passes_gymnasium_and_sb3_checkers(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, **MODE).unwrapped
    K = env.config.world.max_insects
    assert env.observation_space.shape == (obs_size("measurements", K),) == (18 * K + 16,)
    check_env(env, skip_render_check=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # SB3's checker warns about anything it dislikes
        sb3_check_env(gym.make(env_id, **MODE).unwrapped, warn=True)


def test_a_bad_obs_mode_names_obs_mode_and_train_accepts_measurements():
    from pipeline.hyperparams import parse_env_kwargs

    with pytest.raises(ValueError, match="obs_mode must be one of .*'measurements'.*got 'measurement'"):
        HuntingEnv("easy", obs_mode="measurement")
    assert parse_env_kwargs(["obs_mode=measurements"], "AmphibianHunt-v1") == MODE  # train.py / evaluate.py


def _seen_by_each_eye(env):
    """Noise-free, quantized pixels (K, 4) and per-eye visibility (K, 2) of env's insects, from the world's
    own projection (pixel_noise = 0): what each eye detects, computed outside the env kernel."""
    u = env.unwrapped
    s, w, e = u.state, u.config.world, u.config.eye
    eyes = eye_positions(head_position(u._batch.model, s["q"][None]), e)
    uv, _, front = project(eyes, s["pos"][None], s["alive"][None].astype(bool), w, e)
    uv = np.floor(uv[0]) + 0.5 if e.quantize else uv[0]
    inside = (uv >= 0) & (uv < e.resolution)
    seen = np.stack([inside[:, 0] & inside[:, 1], inside[:, 2] & inside[:, 3]], axis=1)
    return uv, seen & (s["alive"].astype(bool) & front[0])[:, None]


def test_each_eye_lists_exactly_what_it_sees_sorted_by_image_coordinate():
    """Every eye detection is one slot of that eye (an insect only one eye sees too: features drops it), none
    else; the valid slots come first, in (u, v) order. The default 110 deg field of view holds all of Snell's
    window (97 deg), so both eyes see every insect; a 70 deg one makes eyes miss insects the other sees."""
    env = gym.make("AmphibianHunt-v1", **MODE, pixel_noise=0.0, n_insects=8, arena_half_width=0.3, fov_deg=70.0)
    K = env.unwrapped.config.world.max_insects
    rng = np.random.default_rng(0)
    one_eyed = several = 0
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for _ in range(150):
            d = decode(env, obs)
            uv, seen = _seen_by_each_eye(env)
            for e in range(EYES):
                valid = d["valid"][0, 0, e]
                n = int(seen[:, e].sum())
                assert valid.tolist() == [True] * n + [False] * (K - n)  # detections first, no gaps
                got = d["uv"][0, 0, e, :n]
                want = np.array(sorted(map(tuple, uv[seen[:, e]][:, 2 * e:2 * e + 2]))).reshape(n, 2)
                np.testing.assert_allclose(got, want, atol=1e-4)  # the same detections, in (u, v) order
                assert [tuple(x) for x in got] == sorted(map(tuple, got))
                assert (frames(obs, K)[0, e, n:] == 0).all()  # empty slots are all zeros
                several += n >= 2
            one_eyed += int((seen[:, 0] != seen[:, 1]).sum())
            vis = env.unwrapped.state["vis"].astype(bool)  # the features' both-eye visibility
            np.testing.assert_array_equal(vis, seen.all(axis=1))
            obs, _, te, tr, _ = env.step(rng.uniform(-1, 1, N_DOF))
            if te or tr:
                break
    assert one_eyed > 0 and several > 0  # the rollouts really met one-eyed detections and orders to check


def _permute_insects(env, perm):
    S = env.unwrapped._batch.S
    for name in INSECT_FIELDS:
        S[name][0] = S[name][0][perm].copy()


def test_the_insects_slot_order_in_the_state_leaks_nothing():
    """Shuffling which state slot holds which insect changes no measurements observation (features mode,
    which writes flow from true identities, is not asked to)."""
    # no noise: the draws are the slots'; the default 8 slots (another max_insects compiles its own kernels)
    kw = dict(**MODE, pixel_noise=0.0, n_insects=5)
    a, b = gym.make("AmphibianHunt-v1", **kw), gym.make("AmphibianHunt-v1", **kw)
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    perm = np.random.default_rng(1).permutation(8)
    assert (perm != np.arange(8)).any()
    _permute_insects(b, perm)
    acts = np.random.default_rng(2).uniform(-1, 1, (80, N_DOF))
    seen = 0
    for act in acts:
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb
        seen += int(decode(a, oa)["valid"][0, 0].sum())
        assert not np.array_equal(a.unwrapped.state["pos"], b.unwrapped.state["pos"])  # really permuted
    assert seen > 100  # detections were there to be ordered


def test_the_frame_encoder_depends_on_the_pixels_not_the_slots():
    rng = np.random.default_rng(3)
    K, c = 7, 128.0
    eye_uv = np.floor(rng.uniform(0, 256, (K, 4))) + 0.5
    eye_uv[2, :2] = eye_uv[5, :2]  # a tie in u and v in the left eye
    eye_uv[4, 2] = eye_uv[1, 2]  # a tie in u in the right eye
    eye_vis = (rng.uniform(size=(K, 2)) < 0.7).astype(np.uint8)
    eye_vis[[1, 2, 4, 5]] = 1
    order = np.empty(K, dtype=np.int64)
    ref = np.full(meas_frame_size(K), np.nan, dtype=np.float32)
    layout.encode_measurement_frame(ref, eye_uv, eye_vis, c, order)
    slots = ref.reshape(EYES, K, SLOT_MEASUREMENT)
    for e in range(EYES):
        n = int(eye_vis[:, e].sum())
        want = sorted(map(tuple, (eye_uv[eye_vis[:, e] == 1][:, 2 * e:2 * e + 2] - c) / c))
        np.testing.assert_allclose(slots[e, :n, :2], want, rtol=1e-6)
        assert (slots[e, :n, 2] == 1).all() and (slots[e, n:] == 0).all()
    for _ in range(20):
        p = rng.permutation(K)
        out = np.full_like(ref, np.nan)
        layout.encode_measurement_frame(out, eye_uv[p], eye_vis[p], c, order)
        np.testing.assert_array_equal(out, ref)


def test_the_history_shifts_one_frame_per_step_and_starts_empty():
    env = gym.make("AmphibianHuntErratic-v1", **MODE, max_episode_steps=30)
    K = env.unwrapped.config.world.max_insects
    rng = np.random.default_rng(5)
    for seed in (0, 1):
        prev = frames(env.reset(seed=seed)[0], K)
        assert prev[0, :, :, 2].sum() > 0  # the first frame sees something
        assert (prev[1:] == 0).all()  # no frame before the episode's first
        for t in range(1, 30):
            obs, _, te, tr, _ = env.step(rng.uniform(-1, 1, N_DOF))
            now = frames(obs, K)
            np.testing.assert_array_equal(now[1:], prev[:-1])
            if t == 1:
                assert (now[2] == 0).all()
            prev = now
            if te or tr:
                break
        assert t > 3 and not np.array_equal(now[0], now[1])  # the frames moved on


def test_the_world_and_the_eyes_are_the_features_modes():
    """The mode changes the observation only: the same rewards, states and stereo measurements, and the
    current frame holds the features' both-eye detections among its own."""
    kw = dict(scenario="standard", n_insects=4)
    f, m = HuntingEnv(**kw), HuntingEnv(**kw, **MODE)
    f.reset(seed=8)
    m.reset(seed=8)
    acts = np.random.default_rng(6).uniform(-1, 1, (60, N_DOF))
    K = m.config.world.max_insects
    for act in acts:
        _, rf, *_ = f.step(act)
        om, rm, *_ = m.step(act)
        assert rf == rm
        sf, sm = f.state, m.state
        for name in ("q", "qd", "pos", "alive", "uv", "vis", "flow", "dist", "rew", "stats"):
            assert np.asarray(sf[name]).tobytes() == np.asarray(sm[name]).tobytes(), name
        d = decode(m, om)
        for e in range(EYES):
            listed = {tuple(x) for x in d["uv"][0, 0, e][d["valid"][0, 0, e]]}
            both = {tuple(x) for x in sm["uv"][sm["vis"].astype(bool)][:, 2 * e:2 * e + 2]}
            assert both <= listed
        np.testing.assert_array_equal(om[MEAS_FRAMES * meas_frame_size(K):],
                                      f._obs()[layout.SLOT_FEATURES * K:])  # the same proprioception


@pytest.mark.parametrize("wavy", [False, True])
def test_measure_eyes_one_measures_what_measure_one_does(wavy):
    # on a flat, bare surface under an open sky, and through waves past floating leaves against a canopy (the
    # ladder's waves, leaves and canopy tiers)
    from envs.world.canopy import spawn_canopy
    from envs.world.leaves import spawn_leaves
    from envs.world.optics import BARE, FLAT
    from envs.world.surface import spawn_waves, surface_at, wave_omega

    rng = np.random.default_rng(7)
    from envs.world import EyeParams, WorldParams

    w, e = WorldParams(), EyeParams(pixel_noise=2.0, fov_deg=70.0)  # narrower than Snell's window: one-eyed detections
    K = 8
    one_eyed = 0
    rough = WorldParams(wave_slope=0.15, leaf_cover=0.3, canopy_cover=0.3)
    cam = eye_record(rough, e)[0]  # the canopy's radius and height (inert without canopy discs)
    surf, leaves, canopy = FLAT, BARE, BARE
    if wavy:
        surf = surface_at(spawn_waves(rng, rough)[None], wave_omega(rough.wave_lengths), np.array([0.3]))[0]
        leaves = spawn_leaves(rng, rough)[0]
        canopy = spawn_canopy(rng, rough)
    for _ in range(200):
        eyes = eye_positions(np.array([[*rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.3, -0.1)]]), e)[0]
        pts = np.column_stack([rng.uniform(-0.4, 0.4, (K, 2)), rng.uniform(0.03, 0.1, K)])
        alive = rng.uniform(size=K) < 0.8
        noise = rng.normal(scale=2.0, size=(K, 4))
        outs = []
        for fn in (measure_one, measure_eyes_one):
            uv, dist, vis, front = np.empty((K, 4)), np.empty((K, 2)), np.empty(K, bool), np.empty(K, bool)
            eye_uv, eye_vis = np.empty((K, 4)), np.empty((K, 2), np.uint8)
            extra = (EyeSight(eye_uv, eye_vis),) if fn is measure_eyes_one else ()
            fn(eyes, pts, alive, noise, cam, Scene(surf, leaves, canopy), Sight(uv, vis, dist, front), *extra)
            outs.append((uv, vis, dist, front))
        for x, y in zip(*outs, strict=True):
            np.testing.assert_array_equal(x, y)
        uv, vis = outs[0][:2]
        np.testing.assert_array_equal(vis, eye_vis.all(axis=1))
        np.testing.assert_array_equal(eye_uv[vis], uv[vis])
        # each eye on its own, from the noise-free projection: noise, then the eye's image bounds
        px, _, front = project(eyes[None], pts[None], alive[None], rough if wavy else w, e,
                               surf[None] if wavy else None, leaves[None] if wavy else None,
                               canopy[None] if wavy else None)
        sees = px[0].reshape(K, EYES, 2).any(axis=-1)  # eye j alone: in front, no leaf over it, no foliage behind
        px = px[0] + noise
        inside = (px >= 0) & (px < e.resolution)
        for j in range(EYES):
            want = alive & sees[:, j] & inside[:, 2 * j] & inside[:, 2 * j + 1]
            np.testing.assert_array_equal(eye_vis[:, j] == 1, want)
            np.testing.assert_array_equal(eye_uv[want, 2 * j:2 * j + 2], px[want, 2 * j:2 * j + 2])
            assert (eye_uv[~want, 2 * j:2 * j + 2] == 0).all()
        one_eyed += int((eye_vis[:, 0] != eye_vis[:, 1]).sum())
    assert one_eyed > 0


def test_only_the_measurements_record_holds_frames():
    """The other modes' state records carry no history: not a byte more to copy than before the mode."""
    sizes = {m: HuntingEnv("standard", obs_mode=m)._batch.S.dtype.itemsize for m in ("features", "state", "pixels")}
    meas = HuntingEnv("standard", **MODE)._batch.S
    assert set(sizes.values()) == {meas.dtype.itemsize - meas["meas"][0].nbytes}
    assert meas["meas"].shape[1:] == (MEAS_FRAMES, meas_frame_size(8))

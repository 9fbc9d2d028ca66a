"""Bad env input is a ValueError naming the parameter at construction, never a TypeError or a
ZeroDivisionError from inside the kernels or a late "physics failed"; scalars for ranges; reset before
step; reset options; SB3's VecVideoRecorder on the SB3 adapter."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from episodes import random_rollout

import envs  # noqa: F401
from envs.hunt import HuntConfig, HuntingEnv, HuntingVectorEnv
from envs.hunt.layout import N_DOF
from envs.world import EyeParams, WorldParams


# ---------------------------------------------------------------- scalars for ranges
@pytest.mark.parametrize("name,scalar,pair", [
    ("n_insects", 2, (2, 2)), ("speed", 0.05, (0.05, 0.05)), ("insect_height", 0.06, (0.06, 0.06)),
])
def test_a_scalar_range_is_the_fixed_range(name, scalar, pair):
    env = gym.make("AmphibianHunt-v1", **{name: scalar})
    assert getattr(env.unwrapped.config.world, name) == pair
    same = HuntingEnv("standard", **{name: pair})
    a, b = random_rollout(env.unwrapped), random_rollout(same)
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_fixed_insect_count_and_speed_from_scalars():
    env = gym.make("AmphibianHunt-v1", n_insects=3, speed=0.02)
    _, info = env.reset(seed=4)
    assert info["insects_spawned"] == 3
    vel = env.unwrapped.state["vel"][:3, :2]
    np.testing.assert_allclose(np.hypot(vel[:, 0], vel[:, 1]), 0.02)


def test_yaml_style_lists_and_numpy_scalars_still_work():
    cfg = HuntConfig.from_kwargs("standard", n_insects=[1, 2], speed=np.float64(0.01), max_insects=np.int64(4))
    assert cfg.world.n_insects == (1, 2) and cfg.world.speed == (0.01, 0.01) and cfg.world.max_insects == 4


# ---------------------------------------------------------------- bad values, named at make()
BAD = [
    # (overrides, parameter the message must name)
    ({"speed": (0, 1e6)}, r"speed must be a \(min, max\) pair or one number with 0 <= min <= max <= 10 m/s"),
    ({"speed": (0.2, 0.1)}, "speed"),
    ({"speed": -0.1}, "speed"),
    ({"speed": "fast"}, "speed"),
    ({"speed": (0.0, math.nan)}, "speed"),
    ({"speed": (0.0, 0.1, 0.2)}, "speed"),
    ({"climb_speed": 1e6}, "climb_speed"),
    ({"climb_speed": -0.01}, "climb_speed"),
    ({"climb_speed": 0.01, "insect_height": 0.05}, "climb_speed and insect_height"),
    ({"n_insects": (1, 9)}, "n_insects"),
    ({"n_insects": 0}, "n_insects"),
    ({"n_insects": 1.5}, "n_insects"),
    ({"n_insects": (1.0, 2.0)}, "n_insects"),
    ({"n_insects": True}, "n_insects"),
    ({"n_insects": "3"}, "n_insects"),
    ({"max_insects": 10**6}, "max_insects"),
    ({"max_insects": 2.0}, "max_insects"),
    ({"insect_height": (0.03, 50.0)}, "insect_height must be within the tongue's reach"),
    ({"insect_height": (-0.01, 0.05)}, "insect_height"),
    ({"body_depth": -0.2}, r"body_depth must be a \(min, max\) pair"),
    ({"body_depth": (-0.2, -0.2)}, "body_depth"),
    ({"body_depth": (-100.0, -0.12)}, "body_depth"),
    ({"body_depth": (-0.3, -0.01)}, "eyes must stay under water"),
    ({"eye_height": 0.05}, "eye_height"),
    ({"arena_half_width": 100.0}, "arena_half_width"),
    ({"arena_half_width": 0.0}, "arena_half_width"),
    ({"arena_half_width": 1e-4}, "speed and arena_half_width"),
    ({"arena_half_width": "wide"}, "arena_half_width"),
    ({"body_margin": -0.1}, "body_margin"),
    ({"capture_radius": 10.0}, "capture_radius"),
    ({"insect_radius": 1.0}, "insect_radius"),
    ({"n_water": 100.0}, "n_water"),
    ({"n_water": 0.5}, "n_water"),
    ({"refraction": "false"}, "refraction"),
    ({"boundary": "wrap"}, "boundary"),
    ({"boundary": ["bounce"]}, "boundary"),
    ({"pixel_noise": 1e9}, "pixel_noise"),
    ({"quantize": "no"}, "quantize"),
    ({"baseline": 100.0}, "baseline"),
    ({"resolution": 10**6}, "resolution"),
    ({"image_size": 10**5}, "image_size"),
    ({"fov_deg": "wide"}, "fov_deg"),
    ({"control_dt": 10}, r"control_dt must be in \[0.001, 0.1\] s"),
    ({"control_dt": 0}, "control_dt"),
    ({"control_dt": -0.02}, "control_dt"),
    ({"control_dt": math.inf}, "control_dt"),
    ({"control_dt": "0.02"}, "control_dt"),
    ({"control_dt": 0.1}, r"physics_substeps: the RK4 step .* use physics_substeps >= 125"),
    ({"physics_substeps": 20}, "physics_substeps"),
    ({"physics_substeps": True}, "physics_substeps"),
    ({"physics_substeps": 40.0}, "physics_substeps"),
    ({"physics_substeps": 10**6}, "physics_substeps"),
    ({"velocity_substeps": 0}, "velocity_substeps"),
    ({"velocity_substeps": 41}, "velocity_substeps"),
    ({"velocity_gain": 1e12}, "velocity_gain"),
    ({"velocity_gain": -1.0}, "velocity_gain"),
    ({"tau_limit": 1e9}, f"tau_limit needs {N_DOF} numbers.*a single number is not broadcast"),
    ({"tau_limit": (1e9,) * N_DOF}, "tau_limit"),
    ({"tau_limit": (0.5,) * 6}, "tau_limit"),
    ({"tau_limit": (0.5, 0.5, 0.5, 0.02, 0.05, 0.005, 0.0)}, "tau_limit"),
    ({"tau_limit": "big"}, "tau_limit"),
    ({"velocity_limit": (1e9,) * N_DOF}, "velocity_limit"),
    ({"strike_threshold": 100.0}, "strike_threshold"),
    ({"strike_threshold": -0.01}, "strike_threshold"),
    ({"w_capture": math.inf}, "w_capture"),
    ({"w_energy": None}, "w_energy"),
    ({"gamma": math.nan}, "gamma"),
    ({"gamma": 0.0}, "gamma"),
    ({"obs_mode": ["pixels"]}, "obs_mode"),
    ({"creature": "frog"}, "creature"),
    ({"creature": {"mass": 1.0}}, "unknown creature parameter 'mass'"),
]


@pytest.mark.parametrize("overrides,match", BAD, ids=[str(b[0])[:60] for b in BAD])
def test_bad_values_are_a_value_error_naming_the_parameter_at_make(overrides, match):
    with pytest.raises(ValueError, match=match) as err:
        gym.make("AmphibianHunt-v1", **overrides)
    assert not isinstance(err.value, TypeError)  # a plain ValueError, not gymnasium's re-raised TypeError
    with pytest.raises(ValueError, match=match):
        HuntConfig.from_kwargs("standard", **overrides)
    with pytest.raises(ValueError, match=match):  # the native vector env checks the same
        HuntingVectorEnv(2, scenario="standard", **overrides)


@pytest.mark.parametrize("cls,kwargs,name", [
    (WorldParams, {"speed": 20.0}, "WorldParams.speed"), (WorldParams, {"n_insects": (2, 1)}, "WorldParams.n_insects"),
    (WorldParams, {"climb_speed": math.nan}, "WorldParams.climb_speed"),
    (WorldParams, {"insect_height": None}, "WorldParams.insect_height"),
    (EyeParams, {"eye_height": math.inf}, "EyeParams.eye_height"),
    (EyeParams, {"resolution": 8.5}, "EyeParams.resolution"),
])
def test_the_parameter_classes_check_alone(cls, kwargs, name):
    with pytest.raises(ValueError, match=name):
        cls(**kwargs)


def test_bounds_are_inclusive_where_documented():
    """The edges of the documented ranges are accepted (and the tiers, unchanged, are inside them)."""
    for tier in ("easy", "standard", "hard"):
        HuntConfig.from_kwargs(tier)
    HuntConfig.from_kwargs("standard", speed=(10.0, 10.0), arena_half_width=10.0, control_dt=0.02)
    HuntConfig.from_kwargs("standard", control_dt=0.1, physics_substeps=125, velocity_substeps=10)
    HuntConfig.from_kwargs("standard", control_dt=0.001, physics_substeps=2, velocity_substeps=1)
    HuntConfig.from_kwargs("standard", physics_substeps=25, insect_height=(0.03, 0.16), max_insects=64)
    HuntConfig.from_kwargs("hard", climb_speed=3.5)  # (0.10 - 0.03) m / 0.02 s
    HuntConfig.from_kwargs("standard", quantize=1, refraction=0)


def test_a_valid_edge_config_runs_with_finite_observations():
    limits = tuple(100 * t for t in (0.5, 0.5, 0.5, 0.02, 0.05, 0.005, 0.2))
    env = gym.make("AmphibianHuntHard-v1", physics_substeps=25, speed=(0.5, 1.0), climb_speed=1.0, tau_limit=limits)
    cfg = env.unwrapped.config
    assert cfg.physics_substeps == 25 and cfg.world.speed == (0.5, 1.0) and cfg.tau_limit == limits
    out = random_rollout(env, steps=40)
    assert len(out) >= 41 and all(np.isfinite(x).all() for x in out)


# ---------------------------------------------------------------- step before reset, reset options
def test_step_before_reset_is_a_clear_error():
    with pytest.raises(gym.error.ResetNeeded):
        gym.make("AmphibianHuntEasy-v1").step(np.zeros(N_DOF))
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before step\(\)"):
        HuntingEnv("easy").step(np.zeros(N_DOF))
    with pytest.raises(gym.error.ResetNeeded, match=r"call reset\(\) before step\(\)"):
        HuntingVectorEnv(2, scenario="easy").step(np.zeros((2, N_DOF)))
    v = HuntingVectorEnv(2, scenario="easy")
    v.reset(seed=0, options={"reset_mask": np.array([True, False])})
    with pytest.raises(gym.error.ResetNeeded, match=r"envs \[1\]"):
        v.step(np.zeros((2, N_DOF)))
    v.reset(seed=0)
    v.step(np.zeros((2, N_DOF)))


def test_reset_options():
    env = HuntingEnv("easy")
    a = env.reset(seed=1)[0]
    np.testing.assert_array_equal(env.reset(seed=1, options={})[0], a)
    np.testing.assert_array_equal(env.reset(seed=1, options=None)[0], a)
    with pytest.raises(ValueError, match=r"takes no options.*\['n_insects'\]"):
        env.reset(seed=1, options={"n_insects": 2})
    with pytest.raises(ValueError, match="options must be a dict"):
        env.reset(options=["reset_mask"])
    with pytest.raises(ValueError, match=r"takes no options"):
        gym.make("AmphibianHuntEasy-v1").reset(options={"foo": 1})
    v = HuntingVectorEnv(2, scenario="easy")
    v.reset(seed=0, options={})
    v.reset(seed=0, options={"reset_mask": np.array([False, True])})
    with pytest.raises(ValueError, match=r"only the option 'reset_mask'.*\['foo'\]"):
        v.reset(options={"foo": 1})


# ---------------------------------------------------------------- SB3: policies, images, video
def test_observation_spaces_and_their_sb3_policies():
    """docs/env.md: features/state are flat Boxes (MlpPolicy), pixels a Dict (MultiInputPolicy)."""
    assert isinstance(HuntingEnv("easy").observation_space, gym.spaces.Box)
    assert isinstance(HuntingEnv("easy", obs_mode="state").observation_space, gym.spaces.Box)
    pixels = HuntingEnv("easy", obs_mode="pixels").observation_space
    assert isinstance(pixels, gym.spaces.Dict) and set(pixels.spaces) == {"eyes", "proprio"}


def test_sb3_adapter_images_and_video(tmp_path):
    from stable_baselines3.common.vec_env import VecVideoRecorder
    from stable_baselines3.common.vec_env.base_vec_env import tile_images

    from envs.hunt.sb3_vec import HuntSB3VecEnv

    plain = HuntSB3VecEnv(2, scenario="easy", seed=0)
    plain.reset()
    with pytest.warns(UserWarning, match="render_mode='rgb_array'"):
        assert plain.get_images() == [None, None]
    venv = HuntSB3VecEnv(2, scenario="easy", seed=0, render_mode="rgb_array")
    assert venv.render_mode == "rgb_array" and venv.metadata["render_fps"] == 50
    venv.reset()
    images = venv.get_images()
    assert len(images) == 2 and all(im.shape == (360, 480, 3) and im.dtype == np.uint8 for im in images)
    assert not np.array_equal(images[0], images[1])  # two envs, two scenes
    np.testing.assert_array_equal(venv.render(), tile_images(images))  # SB3's render() tiles them
    rec = VecVideoRecorder(venv, str(tmp_path), record_video_trigger=lambda s: s == 0, video_length=20)
    rec.reset()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(21):
            rec.step(np.zeros((2, N_DOF), dtype=np.float32))
    rec.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000

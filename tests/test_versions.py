"""Env versions: every tier registered as -v1 (fixed RK4 steps, kept exactly) and -v2 (error-controlled
ROS34PW2 steps); v1 replays bit for bit; v2 is deterministic for 1 vs N envs and any thread count."""

import json
import warnings
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np
import pytest
from v1_record import CASES, case_key, digest

import envs  # noqa: F401
from envs.hunt import SCENARIOS, HuntConfig, HuntingEnv, HuntingVectorEnv
from envs.hunt.layout import N_DOF
from envs.hunt.scenarios import LATEST_VERSION, VERSIONS, env_id, version_of

DIGESTS = json.loads((Path(__file__).parent / "data" / "v1_digests.json").read_text())


@pytest.mark.parametrize("case", CASES, ids=[case_key(i, kw) for i, kw in CASES])
def test_every_v1_case_replays_bit_for_bit(case):
    """Observations, rewards, terminations and states equal those the v1 code gave before v2 existed."""
    name, kwargs = case
    assert digest(name, **kwargs) == DIGESTS[case_key(name, kwargs)]


@pytest.mark.parametrize("tier", list(SCENARIOS))
def test_every_tier_is_registered_at_every_version(tier):
    for version, physics in VERSIONS.items():
        spec = gym.spec(env_id(tier, version))
        assert spec.kwargs == {"scenario": tier, **physics}
        assert spec.max_episode_steps == SCENARIOS[tier]["max_episode_steps"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium notes that v1 is out of date
        v1 = gym.make(env_id(tier, 1)).unwrapped.config
    v2 = gym.make(env_id(tier, 2)).unwrapped.config
    assert v1.integrator == "rk4" and v2.integrator == "rosw"
    assert v1.replace(integrator="rosw") == v2  # the version changes the physics' integrator, nothing else


def test_ids_and_versions_round_trip_and_bad_names_are_value_errors():
    assert env_id("standard") == f"AmphibianHunt-v{LATEST_VERSION}" == "AmphibianHunt-v2"
    assert env_id("hard", 1) == SCENARIOS["hard"]["id"] == "AmphibianHuntHard-v1"
    for tier in SCENARIOS:
        for v in VERSIONS:
            assert version_of(env_id(tier, v)) == v
    with pytest.raises(ValueError, match="unknown tier 'medium'"):
        env_id("medium")
    with pytest.raises(ValueError, match="unknown env version 3"):
        env_id("easy", 3)
    with pytest.raises(ValueError, match="names no env version"):
        version_of("AmphibianHunt-v9")


@pytest.mark.parametrize("overrides, match", [
    ({"integrator": "euler"}, "integrator must be one of"),
    ({"integrator": 1}, "integrator must be one of"),
    ({"integrator_tol": 0.0}, "integrator_tol must be in"),
    ({"integrator_tol": 5e-3}, "integrator_tol must be in"),
    ({"integrator_tol": float("nan")}, "integrator_tol must be in"),
    ({"integrator_tol": "1e-4"}, "integrator_tol must be in"),
])
def test_bad_integrator_settings_name_the_parameter(overrides, match):
    with pytest.raises(ValueError, match=match):
        gym.make("AmphibianHunt-v2", **overrides)


def test_rosw_takes_any_first_step_where_rk4_needs_short_ones():
    """RK4's step must stay <= 0.5 ms (it diverges on the muscles' modes); ROSW's first step may be
    2 ms (or more): its steps are chosen by the error estimate."""
    with pytest.raises(ValueError, match="physics_substeps"):
        HuntConfig.from_kwargs("standard", physics_substeps=10)
    env = HuntingEnv("standard", integrator="rosw", physics_substeps=10)
    env.reset(seed=0)
    for a in np.random.default_rng(0).uniform(-1, 1, (50, N_DOF)):
        obs, *_ = env.step(a)
    assert np.isfinite(obs).all()


def test_v2_counts_its_work_and_spends_less_than_v1():
    """The physics record counts integrator steps, dynamics evaluations and rejections; along random
    torques v2 takes fewer steps and evaluations than v1's 40 substeps per env step."""
    counts = {}
    for version in (1, 2):
        env = HuntingEnv("standard", **VERSIONS[version])
        env.reset(seed=2)
        for a in np.random.default_rng(2).uniform(-1, 1, (100, N_DOF)):
            env.step(a)
        p = env.state["physics"]
        counts[version] = (p["steps"] / 100, p["evaluations"] / 100, p["rejected"] / 100)
    assert counts[1][0] >= 40 and counts[1][2] == 0  # v1: 40 substeps, more where a contact cut one
    assert 1 <= counts[2][0] < 20 and counts[2][1] < counts[1][1] / 2


def test_v2_single_envs_equal_the_vector_env_at_any_thread_count():
    """64 envs (the parallel path) under 1 and 2 numba threads, and each env alone, step identically."""
    n, steps = 64, 30
    acts = np.random.default_rng(4).uniform(-1, 1, (steps, n, N_DOF)).astype(np.float32)
    runs = []
    threads = numba.get_num_threads()
    for t in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
        numba.set_num_threads(t)
        try:
            v = HuntingVectorEnv(n, scenario="hard", integrator="rosw", max_episode_steps=1000)
            out = [v.reset(seed=8)[0]]
            out += [v.step(a)[0] for a in acts]
            runs.append(np.array(out))
        finally:
            numba.set_num_threads(threads)
    for r in runs[1:]:
        np.testing.assert_array_equal(r, runs[0])
    for i in (0, 37, 63):
        e = gym.make("AmphibianHuntHard-v2")
        single = [e.reset(seed=8 + i)[0]] + [e.step(a[i])[0] for a in acts]
        np.testing.assert_array_equal(np.array(single), runs[0][:, i])

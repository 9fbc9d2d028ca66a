"""The hunting env: gymnasium and SB3 conformance, determinism, limits, solvability, vector env."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from episodes import random_rollout
from gymnasium.utils.env_checker import check_env
from oracle import oracle_action

import envs  # noqa: F401
from envs.hunt import SCENARIOS, HuntingEnv, HuntingVectorEnv
from envs.hunt.config import REWARD_WEIGHTS
from envs.hunt.core import REWARD_TERMS
from envs.hunt.layout import N_DOF, obs_size
from envs.hunt.scenarios import LADDER
from envs.hunt.scenarios import env_id as latest_id

TIERS = ["easy", "standard", "hard", *LADDER]  # the ladder's tiers at their default severity (1)
IDS = {t: latest_id(t) for t in TIERS}  # the latest version (v1's behaviour: tests/test_versions.py)


@pytest.mark.parametrize("tier", TIERS)
@pytest.mark.parametrize("obs_mode", ["features", "pixels", "state"])
def test_gymnasium_and_sb3_checkers_pass(tier, obs_mode):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = HuntingEnv(tier, obs_mode=obs_mode)
    check_env(env, skip_render_check=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # SB3's checker warns about anything it dislikes
        sb3_check_env(HuntingEnv(tier, obs_mode=obs_mode), warn=True)


@pytest.mark.parametrize("tier", TIERS)
def test_passive_checker_warns_of_nothing(tier):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(IDS[tier], render_mode="rgb_array")
        env.reset(seed=0)
        for _ in range(20):
            env.step(env.action_space.sample())
        env.render()
    assert [str(w.message) for w in caught] == []


def test_registration_and_make_from_the_package_name():
    env = gym.make("envs:AmphibianHunt-v1")
    assert env.spec.max_episode_steps == 1000 and isinstance(env.unwrapped, HuntingEnv)
    assert gym.spec("AmphibianHuntEasy-v1").max_episode_steps == 500
    assert gym.spec("AmphibianHuntHard-v1").max_episode_steps == 1500
    v = gym.make_vec("AmphibianHunt-v1", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(v, HuntingVectorEnv) and v.num_envs == 3 and v.max_episode_steps == 1000
    assert v.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copied_env_steps_exactly_like_the_original(how):
    """The copy's own state drives its rewards and termination (it once read a detached stats array)."""
    import copy
    import pickle

    env = gym.make("AmphibianHuntEasy-v1")
    env.reset(seed=5)
    twin = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    acts = np.random.default_rng(0).uniform(-1, 1, (40, N_DOF)).astype(np.float32)
    acts[:, 6] = 1.0  # shoot the tongue: rewards move
    rewards = []
    for a in acts:
        o1, r1, t1, u1, i1 = env.step(a)
        o2, r2, t2, u2, i2 = twin.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert (r1, t1, u1, i1) == (r2, t2, u2, i2)
        rewards.append(r2)
    assert len(set(rewards)) > 10  # the copy's rewards really come from its own state
    env.reset(seed=6)  # the original moves on; the copy does not notice
    assert twin.unwrapped.state["t"] == 40


@pytest.mark.parametrize("name", ["AmphibianHuntEasy", "AmphibianHunt", "AmphibianHuntHard"])
def test_a_v0_id_names_the_latest_version(name):
    """v1 changed the physics (every v0 result is void): a v0 id is a one-line error naming the latest id."""
    with pytest.raises(gym.error.DeprecatedEnv) as err:
        gym.make(f"{name}-v0")
    assert f"`{name}-v2`" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("tier", TIERS)
def test_same_seed_same_trajectory_different_seeds_differ(tier):
    a, b, c = (random_rollout(HuntingEnv(tier), s, steps=60, action_seed=0) for s in (5, 5, 6))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])


@pytest.mark.parametrize("tier", TIERS)
def test_ten_thousand_random_steps_stay_in_the_space_and_the_limits(tier):
    env = gym.make(IDS[tier])
    u = env.unwrapped
    lo, hi = np.asarray(u.config.creature.q_lower), np.asarray(u.config.creature.q_upper)
    obs, _ = env.reset(seed=1)
    acts = np.random.default_rng(1).uniform(-1, 1, (10_000, N_DOF)).astype(np.float32)
    for a in acts:
        obs, r, te, tr, info = env.step(a)
        assert env.observation_space.contains(obs) and np.isfinite(r)
        q = u.state["q"]
        assert (q >= lo - 1e-3).all() and (q <= hi + 1e-3).all()
        if te or tr:
            obs, _ = env.reset()


def test_oracle_catches_the_insect_in_easy():
    env = gym.make("AmphibianHuntEasy-v1", action_mode="velocity")
    successes = 0
    for seed in range(5):
        env.reset(seed=seed)
        for _ in range(500):
            _, _, te, tr, info = env.step(oracle_action(env))
            if te or tr:
                break
        successes += info["is_success"]
        assert info["captures"] == info["insects_spawned"] or not te
    assert successes == 5


def test_a_creature_that_never_extends_its_tongue_catches_nothing():
    env = gym.make("AmphibianHuntEasy-v1", action_mode="velocity")
    for seed in range(3):
        env.reset(seed=seed)
        for _ in range(300):
            a = oracle_action(env)
            a[6] = -1.0  # tongue always retracting
            _, _, te, tr, info = env.step(a)
        assert info["captures"] == 0 and info["insects_left"] == 1


def test_reward_terms_add_up_and_sparse_mode_keeps_captures_only():
    env = HuntingEnv("easy", action_mode="velocity")
    env.reset(seed=0)
    total = 0.0
    for _ in range(300):
        _, r, te, _, info = env.step(oracle_action(env))
        terms = [info[k] for k in REWARD_TERMS]
        assert r == pytest.approx(sum(terms))
        total += info["reward_capture"]
        if te:
            break
    assert total == 1.0 and info["energy"] > 0 and info["is_success"]
    sparse = HuntingEnv("easy", action_mode="velocity", reward_mode="sparse")
    sparse.reset(seed=0)
    rs = []
    for _ in range(300):
        _, r, te, _, info = sparse.step(oracle_action(sparse))
        rs.append(r)
        if te:
            break
    assert sorted(set(rs)) == [0.0, 1.0]


def _reward_terms(**weights) -> np.ndarray:
    """Every step's reward terms (steps, terms) of one easy episode: a strike into the empty water, then the
    oracle's catch."""
    env = HuntingEnv("easy", action_mode="velocity", **weights)
    env.reset(seed=0)
    out = np.zeros(N_DOF, dtype=np.float32)
    out[6] = 1.0
    rows = []
    for k in range(300):
        _, r, te, _, info = env.step(out if k < 5 else -out if k < 15 else oracle_action(env))
        rows.append([info[t] for t in REWARD_TERMS])
        assert r == sum(rows[-1])
        if te:
            break
    return np.array(rows)


def test_each_reward_weight_scales_its_own_term_and_every_term_is_written():
    # a term is declared once, as its HuntConfig weight w_<term>: the info key reward_<term> follows from it
    assert REWARD_TERMS == tuple("reward_" + w.removeprefix("w_") for w in REWARD_WEIGHTS)
    ones = {w: 1.0 for w in REWARD_WEIGHTS}
    base = _reward_terms(**ones)
    assert (base != 0).any(axis=0).all(), "a reward term the kernel never writes"
    for i, w in enumerate(REWARD_WEIGHTS):
        off = _reward_terms(**{**ones, w: 0.0})
        assert (off[:, i] == 0).all(), w
        np.testing.assert_array_equal(np.delete(off, i, axis=1), np.delete(base, i, axis=1))


def test_a_strike_that_misses_is_penalized():
    env = HuntingEnv("easy")
    env.reset(seed=0)
    out = np.zeros(N_DOF, dtype=np.float32)
    out[6] = 1.0
    misses = []
    for a in [out] * 10 + [-out] * 10:  # shoot the tongue into the empty water, pull it back
        _, _, _, _, info = env.step(a)
        misses.append(info["reward_miss"])
    assert misses.count(-0.05) == 1 and info["captures"] == 0


@pytest.mark.parametrize("env_id, kwargs", [("AmphibianHuntEasy-v1", {}), ("AmphibianHuntHard-v2", {}),
                                            *[(SCENARIOS[t]["id"], {"severity": 0.5}) for t in LADDER],
                                            # measurements: the frames' history across autoresets too
                                            ("AmphibianHunt-v1", {"obs_mode": "measurements"}),
                                            ("AmphibianHuntErratic-v1", {"obs_mode": "measurements"})])
def test_vector_env_equals_sync_vector_env_step_for_step(env_id, kwargs):
    kw = dict(max_episode_steps=25, **kwargs)
    native = gym.make_vec(env_id, num_envs=4, vectorization_mode="vector_entry_point", **kw)
    sync = gym.make_vec(env_id, num_envs=4, vectorization_mode="sync", **kw)
    o1, i1 = native.reset(seed=3)
    o2, i2 = sync.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    acts = np.random.default_rng(0).uniform(-1, 1, (80, 4, N_DOF)).astype(np.float32)
    resets = 0
    for a in acts:
        r1, r2 = native.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        for k in ("captures", "insects_left", "energy", "reward_approach"):
            np.testing.assert_array_equal(r1[4][k], r2[4][k])
        resets += int(r1[3].sum())
    assert resets >= 8  # autoresets really happened (truncation every 25 steps)


def test_noisy_tier_vector_env_equals_single_envs():
    native = HuntingVectorEnv(3, scenario="hard", max_episode_steps=40)
    singles = [gym.make("AmphibianHuntHard-v1", max_episode_steps=40) for _ in range(3)]
    o = native.reset(seed=11)[0]
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(o[i], e.reset(seed=11 + i)[0])
    acts = np.random.default_rng(1).uniform(-1, 1, (45, 3, N_DOF)).astype(np.float32)
    done = np.zeros(3, bool)
    for a in acts:
        obs, rew, te, tr, _ = native.step(a)
        for i, e in enumerate(singles):
            if done[i]:
                np.testing.assert_array_equal(obs[i], e.reset()[0])
                continue
            oi, ri, tei, tri, _ = e.step(a[i])
            np.testing.assert_array_equal(obs[i], oi)
            assert rew[i] == ri and te[i] == tei and tr[i] == tri
        done = te | tr


def test_without_autoreset_an_ended_env_is_left_as_it_ended_until_reset():
    # the first episodes match next-step autoreset's step for step; then the ended envs wait, and only the
    # two reset by hand step again
    kw = dict(scenario="hard", max_episode_steps=10)
    left = HuntingVectorEnv(4, autoreset_mode=gym.vector.AutoresetMode.DISABLED, **kw)
    ref = HuntingVectorEnv(4, **kw)
    np.testing.assert_array_equal(left.reset(seed=5)[0], ref.reset(seed=5)[0])
    acts = np.random.default_rng(2).uniform(-1, 1, (16, 4, N_DOF))
    for a in acts[:10]:
        r1, r2 = left.step(a), ref.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
    assert r1[3].all()  # every env truncated at its tenth step
    final, t = r1[0].copy(), left._batch.S["t"].copy()
    for a in acts[10:13]:
        obs, rew, te, tr, info = left.step(a)
        np.testing.assert_array_equal(obs, final)  # not stepped: the same observation, the same clock
        np.testing.assert_array_equal(left._batch.S["t"], t)
        assert not (rew.any() or te.any() or tr.any())
    mask = np.array([False, True, False, True])
    obs, _ = left.reset(seed=[None, 9, None, 9], options={"reset_mask": mask})
    fresh = HuntingVectorEnv(1, **kw).reset(seed=9)[0][0]
    np.testing.assert_array_equal(obs[1], fresh)
    obs, rew, te, tr, _ = left.step(acts[13])
    assert (left._batch.S["t"] == [10, 1, 10, 1]).all()  # only the reset envs stepped
    np.testing.assert_array_equal(obs[[0, 2]], final[[0, 2]])
    with pytest.raises(ValueError, match="autoreset_mode must be one of"):
        HuntingVectorEnv(2, autoreset_mode="never")


def test_bad_input_names_the_problem():
    with pytest.raises(ValueError, match="unknown parameter 'speeed'"):
        HuntingEnv("easy", speeed=1.0)
    with pytest.raises(ValueError, match="unknown scenario 'medium'"):
        HuntingEnv("medium")
    with pytest.raises(ValueError, match="action_mode"):
        HuntingEnv("easy", action_mode="force")
    env = HuntingEnv("easy")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must have shape"):
        env.step(np.zeros(6))
    bad = np.zeros(N_DOF)
    bad[2] = np.nan
    with pytest.raises(ValueError, match="action contains NaN"):
        env.step(bad)
    with pytest.raises(ValueError, match="actions must have shape"):
        HuntingVectorEnv(2, scenario="easy").step(np.zeros((3, N_DOF)))


def test_out_of_bound_actions_are_clipped():
    a = np.array([3.0, -7.0, 0.5, 2.0, -2.0, 0.0, 9.0])
    e1, e2 = HuntingEnv("standard"), HuntingEnv("standard")
    e1.reset(seed=2)
    e2.reset(seed=2)
    for _ in range(5):
        o1, r1, *_ = e1.step(a)
        o2, r2, *_ = e2.step(np.clip(a, -1, 1))
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2


def test_kwargs_override_scenario_parameters():
    env = HuntingEnv("standard", n_insects=(5, 5), pixel_noise=0.0, w_energy=0.0)
    env.reset(seed=0)
    assert env.config.world.n_insects == (5, 5) and env.state["spawned"] == 5
    assert env.config.eye.pixel_noise == 0.0 and env.config.w_energy == 0.0
    # the slots set the observation's size (made, not stepped: another max_insects compiles its own kernels)
    assert HuntingEnv("standard", max_insects=5).observation_space.shape == (obs_size("features", 5),)


def test_rgb_array_frames_and_a_recorded_video(tmp_path):
    env = gym.make("AmphibianHuntEasy-v1", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 10  # a scene, not a blank
    env = gym.wrappers.RecordVideo(env, str(tmp_path / "video"), episode_trigger=lambda e: True,
                                   disable_logger=True)
    env.reset(seed=0)
    for _ in range(30):
        env.step(env.action_space.sample())
    env.close()
    videos = list((tmp_path / "video").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


def test_sb3_trains_on_the_native_vector_env():
    from stable_baselines3 import PPO

    from envs.hunt.sb3_vec import HuntSB3VecEnv

    venv = HuntSB3VecEnv(4, scenario="easy", max_episode_steps=20, seed=0)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, verbose=0, seed=0)
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    obs = venv.reset()
    finished = []
    for _ in range(25):  # the 20-step time limit ends every episode once
        obs, rew, dones, infos = venv.step(model.predict(obs)[0])
        finished += [i for i, d in zip(infos, dones, strict=True) if d]
    row = obs_size("features", venv.venv.config.world.max_insects)  # the default K, 8
    assert obs.shape == (4, row) and rew.dtype == np.float32
    assert len(finished) >= 4
    for info in finished:
        assert info["terminal_observation"].shape == (row,)
        assert info["TimeLimit.truncated"] or info["insects_left"] == 0

"""Severity drawn per episode (`envs.hunt.levels`, ``severity_levels``): each env's episode is exactly a
fixed-severity env's at the level its Generator drew first; the levels come uniformly; bad input names the
keyword; training takes it, an evaluation leaves it out."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import yaml

from agents.errors import ConfigError
from envs.hunt import HuntConfig
from envs.hunt.batch import HuntBatch
from envs.hunt.sb3_vec import HuntSB3VecEnv
from envs.hunt.vector import HuntingVectorEnv
from pipeline.hyperparams import check_env_kwargs, parse_env_kwargs

LEVELS = [0.0, 0.5, 1.0]


def test_each_envs_episode_is_the_fixed_severity_episode_of_the_level_it_drew():
    n, steps = 6, 40
    vec = HuntingVectorEnv(n, scenario="leaves", max_episode_steps=1500, severity_levels=LEVELS)
    obs, info = vec.reset(seed=3)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, n, 7))
    got_obs, got_rew = [obs], []
    for a in actions:
        obs, r, term, trunc, info = vec.step(a)
        got_obs.append(obs)
        got_rew.append(r)
        assert not (term | trunc).any()  # one episode each (its insects all still there)
    for b in range(n):
        g = np.random.default_rng(3 + b)
        level = LEVELS[g.integers(len(LEVELS))]
        assert info["severity"][b] == level
        one = HuntBatch(HuntConfig.from_kwargs("leaves", severity=level), 1)
        one.reset([0], [g])
        np.testing.assert_array_equal(one.observations()[0], got_obs[0][b])
        for t, a in enumerate(actions):
            one.step(a[b:b + 1], [g])
            np.testing.assert_array_equal(one.observations()[0], got_obs[t + 1][b])
            assert one.S["reward"][0] == got_rew[t][b]
    assert len(set(info["severity"].tolist())) > 1  # the envs drew different levels


def test_every_episode_draws_its_level_anew_and_uniformly():
    vec = HuntingVectorEnv(64, scenario="forage", max_episode_steps=1500, severity_levels=LEVELS)
    vec.reset(seed=0)
    seen = []
    for _ in range(20):
        vec.reset()  # a None seed keeps each env's Generator going: new episodes, new draws
        seen.append(vec._batch.level.copy())
    seen = np.array(seen)
    share = np.bincount(seen.ravel(), minlength=3) / seen.size
    np.testing.assert_allclose(share, 1 / 3, atol=0.04)
    assert (seen != seen[0]).any(axis=0).mean() > 0.9  # nearly every env changed level at some reset


def test_sb3s_adapter_trains_on_it_and_reports_each_episodes_severity():
    env = HuntSB3VecEnv(4, scenario="dusk", seed=1, severity_levels=[0.0, 1.0])
    env.reset()
    for _ in range(5):
        env.step_async(np.zeros((4, 7), np.float32))
        _, _, _, infos = env.step_wait()
    assert {d["severity"] for d in infos} <= {0.0, 1.0}


@pytest.mark.parametrize(("kwargs", "scenario", "message"), [
    ({"severity_levels": [0, 1]}, "hard", "severity_levels applies to the ladder tiers only"),
    ({"severity_levels": [0.5, 1.5]}, "leaves", r"severity_levels: severity must be a number in \[0, 1\]"),
    ({"severity_levels": []}, "leaves", "severity_levels must be a non-empty list"),
    ({"severity_levels": "0,1"}, "leaves", "severity_levels must be a non-empty list"),
    ({"severity_levels": [0, 1], "severity": 0.5}, "leaves", "severity_levels replaces severity"),
])
def test_bad_levels_are_value_errors_naming_the_keyword(kwargs, scenario, message):
    with pytest.raises(ValueError, match=message):
        HuntingVectorEnv(2, scenario=scenario, **kwargs)


def test_rendering_asks_for_one_severity():
    vec = HuntingVectorEnv(2, scenario="leaves", render_mode="rgb_array", severity_levels=[0.0, 1.0])
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="make the env with severity=, not severity_levels="):
        vec.render()


def test_training_takes_the_levels_and_an_evaluation_leaves_them_out(tmp_path):
    assert parse_env_kwargs(["severity_levels=[0,0.5,1]"], "AmphibianHuntLeaves-v1") == {
        "severity_levels": [0, 0.5, 1]}
    with pytest.raises(ConfigError, match="--env-kwargs: severity_levels applies to the ladder tiers only"):
        check_env_kwargs({"severity_levels": [0, 1]}, "AmphibianHuntHard-v1")
    from pipeline.agent_specs import parse_agents

    model = tmp_path / "ppo-leaves.zip"
    shutil.copyfile("models/ppo-hard.zip", model)
    shutil.copyfile("models/ppo-hard.vecnormalize.pkl", tmp_path / "ppo-leaves.vecnormalize.pkl")
    cfg = yaml.safe_load(open("models/ppo-hard.config.yaml"))
    cfg.update(env="AmphibianHuntLeaves-v1", env_kwargs={"severity_levels": [0, 1], "obs_mode": "features"})
    (tmp_path / "ppo-leaves.config.yaml").write_text(yaml.safe_dump(cfg))
    (spec,) = parse_agents(f"ppo={model}")
    assert spec.env_kwargs == {"obs_mode": "features"}


def test_a_single_env_with_levels_is_the_vector_envs_env():
    import gymnasium as gym

    import envs  # noqa: F401

    n, steps = 3, 30
    vec = HuntingVectorEnv(n, scenario="dusk", max_episode_steps=1500, severity_levels=LEVELS,
                           **{"integrator": "rosw", "integrator_tol": 1e-4, "physics_substeps": 40})
    singles = [gym.make("AmphibianHuntDusk-v2", severity_levels=LEVELS) for _ in range(n)]
    obs = vec.reset(seed=7)[0]
    for b, e in enumerate(singles):
        o, info = e.reset(seed=7 + b)
        np.testing.assert_array_equal(o, obs[b])
        assert info["severity"] == vec._info(np.arange(n))["severity"][b]
    for a in np.random.default_rng(1).uniform(-1, 1, (steps, n, 7)):
        obs, r, te, tr, info = vec.step(a)
        for b, e in enumerate(singles):
            o, rb, teb, _, ib = e.step(a[b])
            np.testing.assert_array_equal(o, obs[b])
            assert rb == r[b] and teb == te[b] and ib["severity"] == info["severity"][b]


def test_a_recipes_levels_train_unless_the_command_line_sets_a_severity(tmp_path):
    from pipeline.hyperparams import merged_env_kwargs
    from pipeline.training import run_config

    cfg = run_config("ppo", "AmphibianHuntDusk-v2", 0, 1000)
    assert cfg["env_kwargs"]["severity_levels"] == [0.0, 0.25, 0.5, 0.75, 1.0]  # configs/ppo.yaml's recipe
    assert "env_kwargs" in cfg["hyperparams"]  # recorded with the recipe, and not an SB3 argument
    cfg = run_config("ppo", "AmphibianHuntDusk-v2", 0, 1000, env_kwargs=["severity=1", "obs_mode=state"])
    assert cfg["env_kwargs"] == {"severity": 1, "obs_mode": "state"}  # a given severity replaces the levels
    assert "env_kwargs" not in run_config("ppo", "AmphibianHuntLatency-v2", 0, 1000)  # severity 1 trains best
    assert merged_env_kwargs({"severity_levels": [0, 1]}, {"obs_mode": "state"}, "AmphibianHuntDebris-v2") == {
        "severity_levels": [0, 1], "obs_mode": "state"}
    with pytest.raises(ConfigError, match="the config's env_kwargs: severity_levels must be a non-empty list"):
        merged_env_kwargs({"severity_levels": []}, {}, "AmphibianHuntDebris-v2")
    with pytest.raises(ConfigError, match="env_kwargs in the config must be a mapping"):
        merged_env_kwargs([1], {}, "AmphibianHuntDebris-v2")

"""Fuzzed input (hypothesis): every HuntConfig, WorldParams and EyeParams keyword with wrong types, NaN, inf,
negative, huge, empty and wrong-shaped values; actions of every odd kind; reset options and seeds; a YAML
hyperparameter; the CLIs' `--env-kwargs` and `--agents` strings. Each case gives a
ValueError naming what is wrong, or an env that steps with finite observations and rewards: never another
exception from deep inside, a hang or a NaN. Each test's case count is its ``max_examples`` (3,100 in all);
the draws are derandomized, so every run tries the same cases and a failure is reproducible from the test
alone (`HYPOTHESIS_SEED`-free CI)."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import envs  # noqa: F401
from envs.hunt import HuntConfig, HuntingEnv, HuntingVectorEnv
from envs.hunt.layout import N_DOF
from envs.world import EyeParams, WorldParams

FIELDS = sorted({f.name for cls in (HuntConfig, WorldParams, EyeParams) for f in dataclasses.fields(cls)}
                - {"world", "eye", "creature"})
ODD = st.one_of(
    st.none(), st.booleans(), st.just(math.nan), st.just(math.inf), st.just(-math.inf),
    st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True), st.just(-1), st.just(0),
    st.just(1e300), st.text(max_size=5), st.just(()), st.just([]), st.just({}),
    st.tuples(st.floats(-10, 10), st.floats(-10, 10)), st.tuples(st.integers(-5, 20), st.integers(-5, 20)),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=9).map(tuple),
    st.just(np.zeros((2, 3))), st.just(object()),
)
FUZZ = settings(max_examples=1000, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def _steps_finitely(env) -> None:
    obs, _ = env.reset(seed=0)
    assert np.isfinite(obs).all()
    rng = np.random.default_rng(0)
    for _ in range(3):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, N_DOF))
        assert np.isfinite(obs).all() and np.isfinite(reward)
        if terminated or truncated:
            env.reset()


@FUZZ
@given(name=st.sampled_from(FIELDS), value=ODD, tier=st.sampled_from(["standard", "hard", "leaves"]))
def test_a_fuzzed_keyword_is_a_named_error_or_an_env_that_steps(name, value, tier):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = HuntingEnv(tier, **{name: value})
    except ValueError as exc:  # (UnknownParameterError is one)
        assert name in str(exc) or "severity" in str(exc), (name, value, str(exc))
        return
    _steps_finitely(env)


ACTIONS = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=9),
    st.lists(st.integers(-10**6, 10**6), min_size=N_DOF, max_size=N_DOF),
    st.just(np.zeros(N_DOF, dtype=np.float16)), st.just(np.zeros(N_DOF, dtype=np.int8)),
    st.just(np.zeros((1, N_DOF))), st.just(np.zeros((N_DOF, 1))), st.just("abcdefg"), st.none(),
    st.just([None] * N_DOF), st.just(np.full(N_DOF, 1e300)), st.just(np.array([True] * N_DOF)),
)


@pytest.fixture(scope="module")
def env():
    return HuntingEnv("standard")


@FUZZ
@given(action=ACTIONS)
def test_a_fuzzed_action_is_a_named_error_or_a_finite_step(env, action):
    env.reset(seed=1)
    try:
        obs, reward, *_ = env.step(action)
    except ValueError as exc:
        assert "action" in str(exc), (action, str(exc))
        return
    a = np.asarray(action, dtype=np.float64)
    assert a.shape == (N_DOF,) and np.isfinite(a).all()  # only a finite 7-vector steps (clamped to [-1, 1])
    assert np.isfinite(obs).all() and np.isfinite(reward)
    assert np.isfinite(env.state["q"]).all()


@settings(max_examples=100, deadline=None, derandomize=True)
@given(actions=st.one_of(st.just(np.full((4, N_DOF), np.nan)), st.just(np.zeros((3, N_DOF))),
                         st.just(np.zeros((4, N_DOF + 1))), st.just("x"),
                         st.lists(st.lists(st.floats(-2, 2), min_size=N_DOF, max_size=N_DOF), min_size=4, max_size=4)))
def test_a_fuzzed_vector_action_is_a_named_error_or_a_finite_step(actions):
    vec = HuntingVectorEnv(4, scenario="standard")
    vec.reset(seed=0)
    try:
        obs, reward, *_ = vec.step(actions)
    except ValueError as exc:
        assert "action" in str(exc), str(exc)
        return
    assert np.isfinite(obs).all() and np.isfinite(reward).all()


@settings(max_examples=100, deadline=None, derandomize=True)
@given(options=st.one_of(st.none(), st.just({}), st.dictionaries(st.text(max_size=4), st.integers(), min_size=1,
                                                                   max_size=3), st.integers(), st.text(max_size=4)),
       seed=st.one_of(st.none(), st.integers(0, 2**63), st.just(-1), st.just(1.5), st.just("7")))
def test_fuzzed_reset_options_and_seeds_are_a_named_error_or_a_reset(env, options, seed):
    try:
        obs, info = env.reset(seed=seed, options=options)
    except ValueError as exc:
        assert "options" in str(exc) or "seed" in str(exc), (options, seed, str(exc))
        return
    assert np.isfinite(obs).all() and isinstance(info, dict)


PPO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "learning_rate", "n_steps", "batch_size", "n_epochs",
            "gamma", "gae_lambda", "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "policy_kwargs")


@settings(max_examples=300, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.one_of(st.sampled_from(PPO_KEYS), st.text(min_size=1, max_size=6)), value=ODD)
def test_a_fuzzed_yaml_hyperparameter_is_a_config_error_or_a_run_config(tmp_path, key, value):
    """A YAML config with one odd hyperparameter (on top of the committed PPO settings): a ConfigError naming
    the key or the file, or a run configuration that holds the value."""
    import yaml

    from agents.errors import ConfigError
    from pipeline.training import run_config

    base = yaml.safe_load(open("configs/ppo.yaml"))["AmphibianHunt-v2"]
    try:
        text = yaml.safe_dump({"AmphibianHunt-v2": {**base, key: value}})
    except yaml.representer.RepresenterError:  # not expressible in YAML (numpy arrays, objects): no such file
        return
    cfg_file = tmp_path / "fuzz.yaml"
    cfg_file.write_text(text)
    try:
        cfg = run_config("ppo", "AmphibianHunt-v2", 0, timesteps=1000, config=cfg_file)
    except ConfigError as exc:
        named = key in str(exc) or repr(key) in str(exc) or str(cfg_file) in str(exc)
        assert "\n" not in str(exc) and named, (key, value, str(exc))
        return
    assert cfg["timesteps"] == 1000


TOKENS = st.sampled_from(["obs_mode", "action_mode", "severity", "n_insects", "pixel_noise", "speed", "=", "==",
                          "pixels", "nan", "inf", "-1", "1e300", "[1, 2]", "{a: 1}", "", " ", "x", "0.5", "true"])


@settings(max_examples=300, deadline=None, derandomize=True)
@given(pairs=st.lists(st.lists(TOKENS, min_size=1, max_size=3).map("".join), max_size=3),
       env_id=st.sampled_from(["AmphibianHunt-v2", "AmphibianHuntLeaves-v2"]))
def test_fuzzed_env_kwargs_flags_are_a_config_error_or_kwargs(pairs, env_id):
    """`--env-kwargs` strings: a one-line ConfigError naming the flag or the name, or keywords the env takes."""
    from agents.errors import ConfigError
    from pipeline.hyperparams import parse_env_kwargs

    try:
        kwargs = parse_env_kwargs(pairs, env_id)
    except ConfigError as exc:
        assert "\n" not in str(exc) and ("--env-kwargs" in str(exc) or any(p.split("=")[0] in str(exc)
                                                                          for p in pairs)), (pairs, str(exc))
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _steps_finitely(HuntingEnv(env_id.removeprefix("AmphibianHunt").removesuffix("-v2").lower() or "standard",
                                   **kwargs))


@settings(max_examples=300, deadline=None, derandomize=True)
@given(text=st.lists(st.sampled_from(["servo", "random", "oracle", "ppo", "sac", "=", ":", "+", ",", "imm",
                                      "earliest_exit", "models/ppo-easy.zip", "nope.zip", "exact", "x", " "]),
                     max_size=6).map("".join))
def test_fuzzed_agents_flags_are_a_config_error_or_agents(text):
    """`evaluate.py --agents` strings: a one-line ConfigError, or agent specs with unique names."""
    from agents.errors import ConfigError
    from pipeline.agent_specs import parse_agents

    try:
        specs = parse_agents(text)
    except ConfigError as exc:
        assert "\n" not in str(exc) and str(exc), text
        return
    assert len({s.name for s in specs}) == len(specs)

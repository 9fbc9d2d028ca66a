"""The assumption ladder: each tier is a registered id with a severity in [0, 1]; severity 0 is its
base tier's world exactly, 1 the harshest documented setting, values in between interpolate the table's named
parameters; and each tier's phenomenon really happens. The gymnasium / SB3 checkers, the random-step limits and
the native-vector-equals-sync test run on every tier in tests/test_env.py."""

import gymnasium as gym
import numpy as np
import pytest
from episodes import first_episode_captures

import envs  # noqa: F401
from envs.hunt import SCENARIOS, HuntConfig
from envs.hunt.scenarios import DEFAULT_SEVERITY, LADDER, LATEST_VERSION, VERSIONS
from envs.hunt.scenarios import env_id as latest_id
from envs.hunt.vector import HuntingVectorEnv
from envs.world.insects import Insects, flight_record, move_one

IDS = [SCENARIOS[t]["id"] for t in LADDER]


def test_every_ladder_tier_is_registered_on_its_base_tier():
    assert LADDER and "erratic" in LADDER
    for tier in LADDER:
        spec, base = gym.spec(SCENARIOS[tier]["id"]), SCENARIOS[SCENARIOS[tier]["base"]]
        assert spec.kwargs == {"scenario": tier, **VERSIONS[1]}  # the v1 id: v1's integrator spelled out
        assert spec.max_episode_steps == base["max_episode_steps"]
        assert gym.spec(latest_id(tier)).kwargs == {"scenario": tier, **VERSIONS[LATEST_VERSION]}
        assert spec.vector_entry_point == "envs.hunt.vector:HuntingVectorEnv"
        assert SCENARIOS[tier]["breaks"] and SCENARIOS[tier]["severity"]


@pytest.mark.parametrize("tier", LADDER)
def test_severity_zero_is_the_base_tier_bit_for_bit(tier):
    base = SCENARIOS[tier]["base"]
    assert HuntConfig.from_kwargs(tier, severity=0) == HuntConfig.from_kwargs(base)
    for mode in ("features", "state", "measurements"):
        a = gym.make(SCENARIOS[base]["id"], obs_mode=mode)
        b = gym.make(SCENARIOS[tier]["id"], severity=0.0, obs_mode=mode)
        for seed in (0, 1, 10000):
            np.testing.assert_array_equal(a.reset(seed=seed)[0], b.reset(seed=seed)[0])
            for act in np.random.default_rng(seed).uniform(-1, 1, (120, 7)).astype(np.float32):
                ra, rb = a.step(act), b.step(act)
                np.testing.assert_array_equal(ra[0], rb[0])
                assert ra[1:] == rb[1:]
    va = gym.make_vec(SCENARIOS[base]["id"], num_envs=6, vectorization_mode="vector_entry_point")
    vb = gym.make_vec(SCENARIOS[tier]["id"], num_envs=6, vectorization_mode="vector_entry_point", severity=0)
    np.testing.assert_array_equal(va.reset(seed=7)[0], vb.reset(seed=7)[0])
    for act in np.random.default_rng(2).uniform(-1, 1, (60, 6, 7)).astype(np.float32):
        for x, y in zip(va.step(act)[:4], vb.step(act)[:4], strict=True):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("tier", LADDER)
def test_severity_interpolates_the_named_parameters(tier):
    table = SCENARIOS[tier]["severity"]

    def value(cfg, name):
        return next(getattr(o, name) for o in (cfg.world, cfg.eye, cfg) if hasattr(o, name))

    half, full = HuntConfig.from_kwargs(tier, severity=0.5), HuntConfig.from_kwargs(tier, severity=1)
    default = HuntConfig.from_kwargs(tier)
    assert DEFAULT_SEVERITY == 1.0 and default == full
    for name, (lo, hi) in table.items():
        assert value(full, name) == hi
        mid = 0.5 * (np.asarray(lo) + np.asarray(hi))
        if isinstance(lo, int) and isinstance(hi, int):  # a count: rounded half up
            mid = int(np.floor(mid + 0.5))
            assert isinstance(value(half, name), int)
        np.testing.assert_allclose(value(half, name), mid, rtol=1e-15)
    # an explicit parameter wins over the severity's
    name = next(iter(table))
    lo, hi = table[name]
    assert value(HuntConfig.from_kwargs(tier, severity=1, **{name: lo}), name) == lo
    env = gym.make(SCENARIOS[tier]["id"], severity=0.5)
    assert env.unwrapped.config == half


@pytest.mark.parametrize("bad", [1.5, -0.1, float("nan"), float("inf"), True, "0.5", None, [0.5]])
@pytest.mark.parametrize("env_id", IDS)
def test_a_bad_severity_is_a_value_error_naming_it(env_id, bad):
    if bad is None:  # None is the default severity
        gym.make(env_id, severity=None)
        return
    with pytest.raises(ValueError, match=r"severity must be a number in \[0, 1\] for " + env_id):
        gym.make(env_id, severity=bad)
    with pytest.raises(ValueError, match=r"severity must be a number in \[0, 1\]"):
        HuntingVectorEnv(2, scenario=gym.spec(env_id).kwargs["scenario"], severity=bad)


@pytest.mark.parametrize("env_id", ["AmphibianHuntEasy-v1", "AmphibianHunt-v1", "AmphibianHuntHard-v1"])
def test_a_base_tier_takes_no_severity(env_id):
    with pytest.raises(ValueError, match="unknown parameter 'severity'.*only the ladder tiers") as err:
        gym.make(env_id, severity=0.5)
    assert isinstance(err.value, TypeError)  # like any unknown keyword (what TorchRL probes for)


def test_severity_through_the_cli_parsers_and_a_base_tiers_hyperparameters():
    from pipeline.hyperparams import ConfigError, load_hyperparams, parse_env_kwargs

    for env_id in IDS:
        assert parse_env_kwargs(["severity=0.5"], env_id) == {"severity": 0.5}
        with pytest.raises(ConfigError, match=r"--env-kwargs: severity must be a number in \[0, 1\]"):
            parse_env_kwargs(["severity=2"], env_id)
        base = SCENARIOS[SCENARIOS[gym.spec(env_id).kwargs["scenario"]]["base"]]["id"]
        for algo in ("ppo", "sac"):
            assert load_hyperparams(f"configs/{algo}.yaml", env_id) == load_hyperparams(f"configs/{algo}.yaml", base)
    with pytest.raises(ConfigError, match="--env-kwargs: unknown parameter 'severity'"):
        parse_env_kwargs(["severity=0.5"], "AmphibianHunt-v1")


# ---------------------------------------------------------------- erratic: AmphibianHuntErratic-v1
def _episode(severity, n=16, steps=400, seed=10000):
    """Insect positions / velocities / alive (steps + 1, n, K, ...) of n envs whose tongue stays in."""
    vec = gym.make_vec("AmphibianHuntErratic-v1", num_envs=n, vectorization_mode="vector_entry_point",
                       severity=severity)
    vec.reset(seed=seed)
    S = vec.unwrapped._batch.S
    act = np.zeros((n, 7), np.float32)
    act[:, 6] = -1.0  # keep the tongue in: nothing is caught
    pos, vel, alive = [S["pos"].copy()], [S["vel"].copy()], [S["alive"].astype(bool)]
    for _ in range(steps):
        vec.step(act)
        pos.append(S["pos"].copy())
        vel.append(S["vel"].copy())
        alive.append(S["alive"].astype(bool))
    return vec, np.array(pos), np.array(vel), np.array(alive)


def test_erratic_insects_fly_on_exactly_the_draws_the_batch_replays():
    """HuntBatch.flight_noise replays the flight draws of the episode (what the reachability bound flies the
    insects with): move_one on them from the first state reproduces every insect's path bit for bit."""
    vec, pos, vel, alive = _episode(1.0, n=6, steps=300)
    batch = vec.unwrapped._batch
    assert (alive == alive[0]).all()  # the tongue stayed in: every insect still flies
    noise = batch.flight_noise(np.arange(6), 300)
    F = flight_record(batch.config.world, batch.config.control_dt)[0]
    for b in range(6):
        p, v = pos[0, b].copy(), vel[0, b].copy()
        a, lost = alive[0, b].copy(), np.zeros(batch.K, bool)
        for t in range(300):
            move_one(Insects(p, v, a, lost), noise[b, t], F)
            np.testing.assert_array_equal(p, pos[t + 1, b])
            np.testing.assert_array_equal(v, vel[t + 1, b])
    assert noise.std() > 0.9 and not np.any(HuntingVectorEnv(2, scenario="standard")._batch.flight_noise([0], 9))


def test_erratic_insects_turn_at_the_documented_spread_and_constant_ones_never_do():
    table = SCENARIOS["erratic"]["severity"]
    _, _, vel, alive = _episode(1.0, n=32, steps=400)
    live = alive[100:]  # after 2 s: 8 time constants, the velocity is stationary
    v = vel[100:][live]
    np.testing.assert_allclose(v[:, :2].std(), table["flight_sigma"][1], rtol=0.06)
    np.testing.assert_allclose(v[:, 2].std(), table["flight_sigma_z"][1], rtol=0.06)
    _, _, still, alive0 = _episode(0.0, n=8, steps=100)
    speed = np.linalg.norm(still, axis=-1)
    np.testing.assert_array_equal(speed, np.broadcast_to(speed[0], speed.shape))  # constant (bounces flip only)


def _bound_inputs(vec):
    from envs.creature import CreatureModel
    from envs.world import head_position
    from envs.world.ceiling import ReachModel

    batch = vec.unwrapped._batch
    steps = vec.unwrapped.max_episode_steps
    S = batch.S
    head = head_position(CreatureModel(batch.config.creature), S["q"])
    model = ReachModel.from_config(batch.config, steps)
    return model, (S["pos"].copy(), S["vel"].copy(), S["alive"].astype(bool), head), steps


def test_the_bound_flies_erratic_insects_on_the_envs_own_draws():
    """The reachability bound's paths (envs.world.ceiling._paths) are the env's insect paths, bit for bit."""
    from envs.world.ceiling import _paths

    vec = gym.make_vec("AmphibianHuntErratic-v1", num_envs=5, vectorization_mode="vector_entry_point")
    vec.reset(seed=10000)
    model, (pos0, vel0, alive0, _), _ = _bound_inputs(vec)
    assert model.erratic
    noise = vec.unwrapped._batch.flight_noise(np.arange(5), 200)
    S = vec.unwrapped._batch.S
    act = np.zeros((5, 7), np.float32)
    act[:, 6] = -1.0
    paths = [_paths(pos0[b], vel0[b], np.flatnonzero(alive0[b]), 200, model.flight()[0], noise[b]) for b in range(5)]
    for k in range(200):
        for b in range(5):
            start, velo, _ = paths[b]
            np.testing.assert_array_equal(start[k], S["pos"][b][alive0[b]])
            np.testing.assert_array_equal(velo[k], S["vel"][b][alive0[b]])
        vec.step(act)


def test_the_bound_needs_the_flight_draws_and_holds_for_every_agent_on_erratic_flight():
    from agents import RandomAgent, VisualServoAgent
    from envs.world.ceiling import reachability_counts

    n = 8
    totals = []
    for make in (VisualServoAgent.from_env, lambda env: RandomAgent(0)):
        vec = HuntingVectorEnv(n, scenario="erratic", max_episode_steps=1000)
        agent = make(vec)
        obs, _ = vec.reset(seed=10000)
        model, args, steps = _bound_inputs(vec)
        with pytest.raises(ValueError, match="flight_noise: erratic flight needs the episodes' own flight draws"):
            reachability_counts(model, *args)
        with pytest.raises(ValueError, match="flight_noise must have shape"):
            reachability_counts(model, *args, np.zeros((n, 10, 8, 3)))
        best = reachability_counts(model, *args, vec._batch.flight_noise(np.arange(n), steps))[:, 1]
        captures = first_episode_captures(vec, agent, obs, steps)
        assert (captures <= best).all(), (captures, best)
        totals.append(captures.sum())
    assert totals[0] > 0  # the servo catches: the comparison is not vacuous


# ---------------------------------------------------------------- evasive: AmphibianHuntEvasive-v1
def _evasive_flight(**changes):
    from envs.world import WorldParams

    world = WorldParams(**{"evade_distance": 0.08, "evade_speed": 0.5, "insect_height": (0.02, 0.5),
                           "arena_half_width": 1.0, **changes})
    return flight_record(world, 0.02)[0], world


def test_an_insect_the_tip_looms_at_takes_off_after_the_latency_into_the_sector_at_the_escape_speed():
    from envs.world.insects import evade_one

    F, world = _evasive_flight()
    K = 400
    rng = np.random.default_rng(3)
    pos = np.column_stack([rng.uniform(-0.03, 0.03, (K, 2)), np.full(K, 0.2)])
    vel = np.zeros((K, 3))
    alive, lost = np.ones(K, dtype=np.bool_), np.zeros(K, dtype=np.bool_)
    alarm, flee = np.zeros(K), np.zeros((K, 3))
    tip0, tip1 = np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 0.15])  # 2.5 m/s up at the insects, 5 cm off
    latency_steps = int(np.ceil(world.evade_latency / F["dt"] - 1e-9))
    for step in range(latency_steps + 1):
        noise = rng.standard_normal((K, 5))
        move_one(Insects(pos, vel, alive, lost), noise, F)
        took_off = evade_one(pos, vel, alive, alarm, flee, tip0, tip1, noise, F)
        tip0 = tip1  # the tip stays where it got to
        if step < latency_steps:
            assert took_off == 0 and np.all(vel == 0.0) and np.all(alarm > 0)
    assert took_off == K
    np.testing.assert_allclose(np.linalg.norm(vel, axis=1), world.evade_speed, rtol=1e-12)
    to_tip = tip1 - pos
    cos = np.sum(vel * to_tip, axis=1) / (np.linalg.norm(vel, axis=1) * np.linalg.norm(to_tip, axis=1))
    angle = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    assert angle.min() >= 90 - 1e-6 and angle.max() <= 180 + 1e-6
    counts = np.histogram(angle, bins=3, range=(90, 180))[0]  # uniform over the sector
    assert np.all(np.abs(counts - K / 3) < 4 * np.sqrt(K / 3))
    # it flees for evade_time at the escape velocity (no erratic flight here), then calms
    v0 = vel.copy()
    for _ in range(int(round(world.evade_time / F["dt"]))):  # calm 0.30 s after takeoff
        noise = rng.standard_normal((K, 5))
        move_one(Insects(pos, vel, alive, lost), noise, F)
        evade_one(pos, vel, alive, alarm, flee, tip0, tip1, noise, F)
    assert np.all(alarm == 0) and np.all(flee == 0)
    np.testing.assert_array_equal(vel, v0)  # 15 cm at most: no bounce


def test_a_slow_or_far_tip_alarms_nobody_and_the_flight_is_the_erratic_tiers():
    from envs.world.insects import evade_one

    F, _ = _evasive_flight(flight_sigma=0.1, flight_sigma_z=0.04, flight_rate=4.0)
    G, _ = _evasive_flight(flight_sigma=0.1, flight_sigma_z=0.04, flight_rate=4.0, evade_distance=0.0)
    K, rng = 8, np.random.default_rng(0)
    pos = np.column_stack([rng.uniform(-0.3, 0.3, (K, 2)), np.full(K, 0.2)])
    a = [pos.copy(), np.zeros((K, 3)), np.ones(K, dtype=np.bool_), np.zeros(K, dtype=np.bool_)]
    b = [x.copy() for x in a]
    alarm, flee = np.zeros(K), np.zeros((K, 3))
    for t in range(300):
        noise = rng.standard_normal((K, 5))
        # the tip under the first insect, closing slowly (0.1 m/s), or sweeping fast far away
        tip0 = a[0][0] - [0, 0, 0.05 - 0.002 * (t % 2)] if t < 100 else np.array([2.0, 0.0, t * 0.1])
        tip1 = tip0 + ([0, 0, 0.002] if t < 100 else [0, 0, 0.1])
        move_one(Insects(*a), noise, F)
        assert evade_one(a[0], a[1], a[2], alarm, flee, tip0, tip1, noise, F) == 0
        move_one(Insects(*b), noise, G)
    assert np.all(alarm == 0)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_evasive_insects_escape_in_the_env_and_the_bound_is_refused():
    from agents import VisualServoAgent
    from envs.world.ceiling import ReachModel
    from pipeline.bounds import has_bound

    env = gym.make("AmphibianHuntEvasive-v1")
    agent = VisualServoAgent.from_env(env)
    obs, _ = env.reset(seed=10000)
    alarmed = 0
    for _ in range(500):
        obs, *_ = env.step(agent.predict(obs, deterministic=True)[0])
        alarmed += int(np.count_nonzero(env.unwrapped._batch.S["alarm"] > 0))
    assert alarmed > 0
    cfg = env.unwrapped.config
    with pytest.raises(ValueError, match="unavailable for evading insects"):
        ReachModel.from_config(cfg, 1000)
    vec = gym.make_vec("AmphibianHuntEvasive-v1", num_envs=2, vectorization_mode="vector_entry_point")
    assert not has_bound(vec)
    assert has_bound(gym.make_vec("AmphibianHunt-v1", num_envs=2, vectorization_mode="vector_entry_point"))
    with pytest.raises(ValueError, match="evade_speed"):
        HuntConfig.from_kwargs("evasive", evade_speed=5.0)


def test_a_world_outside_the_bounds_model_is_evaluated_without_a_bound():
    """Insects faster than the body (an exploration override): the bound's model refuses the world, so a row
    has its capture rate and no bound, instead of a ValueError from inside the bound."""
    from pipeline.agent_specs import parse_agents
    from pipeline.bounds import bound_refusal
    from pipeline.evaluation import evaluate_agent

    fast = {"speed": [0.0, 3.0]}
    vec = gym.make_vec("AmphibianHunt-v1", num_envs=2, vectorization_mode="vector_entry_point", **fast)
    assert "faster than the insects' boxes" in bound_refusal(vec)
    assert bound_refusal(gym.make_vec("AmphibianHunt-v1", num_envs=2, vectorization_mode="vector_entry_point")) is None
    (servo,) = parse_agents("servo")
    row = evaluate_agent(servo, "AmphibianHunt-v1", 2, 10000, fast)
    assert row["reachability_bound"] is None and row["normalized_capture_rate"] is None
    assert row["normalized_capture_rate_ci95"] == [None, None] and 0.0 <= row["capture_rate"] <= 1.0
    assert "faster than the insects' boxes" in row["bound_refusal"]
    # erratic flight: the start's speeds pass, the episode's own paths outrun the body
    erratic = evaluate_agent(servo, "AmphibianHuntErratic-v1", 2, 10000, {"flight_sigma": 0.5})
    assert erratic["reachability_bound"] is None and "faster than the insects' boxes" in erratic["bound_refusal"]
    assert evaluate_agent(servo, "AmphibianHuntErratic-v1", 2, 10000)["bound_refusal"] is None


def test_only_the_bounds_own_refusal_means_no_bound(monkeypatch):
    """A ValueError that is not the bound's refusal (a bug, bad numbers) propagates: it never becomes a row
    without a bound."""
    from envs.world import ceiling
    from pipeline.bounds import bound_refusal

    vec = gym.make_vec("AmphibianHunt-v1", num_envs=2, vectorization_mode="vector_entry_point")

    def broken(*args, **kwargs):
        raise ValueError("math domain error")

    monkeypatch.setattr(ceiling.ReachModel, "from_config", classmethod(lambda cls, *a, **k: broken()))
    with pytest.raises(ValueError, match="math domain error"):
        bound_refusal(vec)

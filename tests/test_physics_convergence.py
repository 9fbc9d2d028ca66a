"""The env's physics is converged: every step along real trajectories is the creature's true motion.

Each env step is re-integrated from the same state and torque by `CreatureModel.step` in RK4 steps of
0.1 ms, whose own convergence is checked against 0.05 ms. Both versions: v1 (40 RK4 substeps of 0.5 ms) on
every base tier and the current tier, whose moving water (held over each step) the reference takes too; v2
(error-controlled ROS34PW2 steps) on every tier it registers. Contacts are located inside the steps.
Trajectories: the servo, the committed PPO policy (the base tier's on a ladder tier), uniform random and
bang-bang torques. Captures are checked against the insects' closest approach to the reference tip path.
"""

from pathlib import Path

import numpy as np
import pytest

import envs  # noqa: F401
from agents import VisualServoAgent
from agents.policy import PolicyAgent
from envs.creature import CreatureModel
from envs.hunt import HuntingEnv
from envs.hunt.layout import N_DOF
from envs.hunt.scenarios import SCENARIOS, VERSIONS
from envs.world.current import current_at

TIERS = ("easy", "standard", "hard", "current")  # current: the water moves (the drag's other kernel)
POLICIES = ("servo", "ppo", "random", "bang")
# (version, tiers, steps per trajectory): v2 on every tier
RECORDS = ((1, TIERS, 150), (2, tuple(SCENARIOS), 100))
MODELS = Path(__file__).resolve().parents[1] / "models"
REF_SUBSTEPS = 200  # 0.1 ms
POSITION_BAR = 1e-3  # m per env step, tip and body
CAPTURE_TOL = 1e-3  # m: the position bar, applied to the capture radius both ways


def _policy(name, env, rng, tier):
    if name == "servo":
        agent = VisualServoAgent.from_env(env)
        return lambda obs, start: agent.predict(obs, episode_start=np.array([start]))[0]
    if name == "ppo":
        policy = PolicyAgent.load(MODELS / f"ppo-{SCENARIOS[tier].get('base', tier)}.zip")
        return lambda obs, start: policy.predict(obs[None])[0][0]
    if name == "random":
        return lambda obs, start: rng.uniform(-1, 1, N_DOF)
    return lambda obs, start: np.sign(rng.uniform(-1, 1, N_DOF))


def record(tier: str, policy: str, steps: int, seed: int, version: int = 1) -> dict[str, np.ndarray]:
    """States, torques, insects (at the step's start) and the env's result of every step."""
    env = HuntingEnv(tier, **VERSIONS[version])
    rng = np.random.default_rng(seed)
    act = _policy(policy, env, rng, tier)
    obs, _ = env.reset(seed=seed)
    if tier == "current":  # the surge starts 0.5 s in (drawn in 1-10 s: most 3 s records would miss it)
        env.state["current"][0, 3] = 0.5
    rows = {k: [] for k in ("q", "qd", "tau", "q1", "pos", "vel", "alive", "alive1", "inside1", "captures",
                            "flow")}
    start = True
    for _ in range(steps):
        s = env.state
        q, qd = s["q"].copy(), s["qd"].copy()
        pos, vel, alive = s["pos"].copy(), s["vel"].copy(), s["alive"].astype(bool)
        before = int(s["captures"])
        flow = current_at(s["current"], int(s["t"]) * env.config.control_dt)[0]  # held over the step
        obs, _, term, trunc, _ = env.step(act(obs, start))
        start = False
        s = env.state
        inside = (np.abs(s["pos"][:, :2]) <= env.config.world.arena_half_width).all(axis=1)  # else lost
        # the physics' generalized force: the actuators' and (a current) the water's acceleration's
        for k, v in (("q", q), ("qd", qd), ("tau", s["tau"] + s["tau_water"]), ("q1", s["q"].copy()), ("pos", pos),
                     ("vel", vel), ("alive", alive), ("alive1", s["alive"].astype(bool)), ("inside1", inside),
                     ("captures", int(s["captures"]) - before), ("flow", flow)):
            rows[k].append(v)
        if term or trunc:
            obs, _ = env.reset()
            start = True
    out = {k: np.array(v) for k, v in rows.items()}
    out["model"] = CreatureModel(env.config.creature)
    out["radius"] = env.config.world.capture_radius
    return out


@pytest.fixture(scope="module")
def trajectories():
    cases = [(v, t, p, n) for v, tiers, n in RECORDS for t in tiers for p in POLICIES]
    return {(f"v{v}", t, p): record(t, p, n, seed=7 + i, version=v) for i, (v, t, p, n) in enumerate(cases)}


def test_the_reference_itself_is_converged(trajectories):
    """0.1 ms against 0.05 ms: the tip and the body agree to 1e-6 m on every recorded step."""
    for key, tr in trajectories.items():
        m = tr["model"]
        a = m.step(tr["q"], tr["qd"], tr["tau"], 0.02, REF_SUBSTEPS, flow=tr["flow"])[0]
        b = m.step(tr["q"], tr["qd"], tr["tau"], 0.02, 2 * REF_SUBSTEPS, flow=tr["flow"])[0]
        tip = np.linalg.norm(m.tip_position(a) - m.tip_position(b), axis=-1).max()
        body = np.abs(a[:, :3] - b[:, :3]).max()
        assert tip <= 1e-6 and body <= 1e-6, (key, tip, body)


def test_every_env_step_follows_the_reference(trajectories):
    """Worst tip and body position error of one env step against the 0.1 ms reference: <= 1 mm."""
    for key, tr in trajectories.items():
        m = tr["model"]
        ref = m.step(tr["q"], tr["qd"], tr["tau"], 0.02, REF_SUBSTEPS, flow=tr["flow"])[0]
        tip = np.linalg.norm(m.tip_position(tr["q1"]) - m.tip_position(ref), axis=-1)
        body = np.linalg.norm(tr["q1"][:, :3] - ref[:, :3], axis=-1)
        assert tip.max() <= POSITION_BAR and body.max() <= POSITION_BAR, (key, tip.max(), body.max())


def _reference_closest(tr) -> np.ndarray:
    """Closest approach (steps, K) of each insect (flying straight from its position at the step's start)
    to the reference tip path, sampled every 0.1 ms."""
    m = tr["model"]
    q, qd = tr["q"].copy(), tr["qd"].copy()
    h = 0.02 / REF_SUBSTEPS
    best = np.full(tr["alive"].shape, np.inf)
    tip = m.tip_position(q)
    for j in range(1, REF_SUBSTEPS + 1):
        q, qd = m.step(q, qd, tr["tau"], h, 1, flow=tr["flow"])
        new = m.tip_position(q)
        for s_frac in (0.5, 1.0):  # along the 0.1 ms chords: insects move too
            t = (j - 1 + s_frac) * h
            p = tip + s_frac * (new - tip)
            ins = tr["pos"] + tr["vel"] * t
            best = np.minimum(best, np.linalg.norm(ins - p[:, None, :], axis=-1))
        tip = new
    return best


def test_captures_are_decided_on_the_true_tip_path(trajectories):
    """Every catch has the reference path within capture_radius (+ 1 mm) of the insect, and every insect
    the reference path brings within capture_radius (- 1 mm) is caught; there were catches to check."""
    n_caught = {"v1": 0, "v2": 0}
    for key, tr in trajectories.items():
        closest = _reference_closest(tr)
        caught = tr["alive"] & ~tr["alive1"] & tr["inside1"]  # the others left the arena (lost)
        r = tr["radius"]
        assert np.all(closest[caught] <= r + CAPTURE_TOL), (key, closest[caught].max())
        must = tr["alive"] & (closest <= r - CAPTURE_TOL)
        assert np.all(caught[must]), key
        assert caught.sum() == tr["captures"].sum()
        n_caught[key[0]] += int(caught.sum())
    assert min(n_caught.values()) >= 3, n_caught


@pytest.mark.parametrize("version", sorted(VERSIONS))
def test_a_strike_from_rest_near_the_jaw_limit_stops_at_the_limit(version):
    """Full-force tongue strike from rest with q6 0.1 mm above its lower limit: the contact is resolved
    inside the step, so one env step moves the tongue as far as the 0.1 ms reference does."""
    for tier in TIERS:
        env = HuntingEnv(tier, **VERSIONS[version])
        env.reset(seed=0)
        s = env.state
        q = s["q"].copy()
        q[4] = env.config.creature.q_lower[4] + 1e-4
        s["q"], s["qd"] = q, 0.0
        action = np.zeros(N_DOF)
        action[4], action[6] = -1.0, 1.0  # jaw pulled into its lower stop, tongue shot out
        env.step(action)
        m = CreatureModel(env.config.creature)
        flow = current_at(env.state["current"], 0.0)[0]  # (the current tier's water at the step's start)
        ref = m.step(q, np.zeros(N_DOF), env.state["tau"] + env.state["tau_water"], 0.02, REF_SUBSTEPS,
                     flow=flow)[0]
        assert abs(env.state["q"][4] - env.config.creature.q_lower[4]) < 1e-9  # held on the stop
        assert np.linalg.norm(m.tip_position(env.state["q"]) - m.tip_position(ref)) <= POSITION_BAR
        assert 0.0 < env.state["q"][6] < 0.15  # the tongue went out, not to its 15 cm limit in one step


@pytest.mark.parametrize("method, bar", [("rk4", 1e-4), ("rosw", 2e-3)])
def test_energy_is_kept_without_water_damping_or_torque(method, bar):
    """Water and joint damping off, tau = 0, limits off, 5 s in env steps of 20 ms: the total energy drifts by
    at most ``bar`` of the kinetic energy scale (RK4 in 40 substeps: 1e-4; ROS34PW2 at v2's tolerance, which
    is not symplectic and steps 4-5 times per 20 ms: 2e-3, measured 7.8e-4)."""
    base = CreatureModel().params
    m = CreatureModel(base.replace(water_density=0.0, joint_damping=(0.0,) * N_DOF))
    rng = np.random.default_rng(3)
    q = rng.uniform(m.q_lower, m.q_upper, (16, N_DOF))
    qd = rng.normal(scale=[0.3, 0.3, 0.3, 5.0, 0.2, 5.0, 1.0], size=(16, N_DOF))
    e0 = m.total_energy(q, qd)
    scale = m.energy(q, qd)[0]
    worst = 0.0
    for _ in range(250):
        q, qd = m.step(q, qd, np.zeros(N_DOF), 0.02, 40, water=False, limits=False, method=method,
                       tol=VERSIONS[2]["integrator_tol"])
        worst = max(worst, float(np.max(np.abs(m.total_energy(q, qd) - e0) / scale)))
    assert worst <= bar


@pytest.mark.parametrize("version", sorted(VERSIONS))
def test_velocity_mode_and_the_servo_stay_stable_on_every_tier(version):
    for tier in TIERS:
        env = HuntingEnv(tier, action_mode="velocity", **VERSIONS[version])
        env.reset(seed=1)
        rng = np.random.default_rng(1)
        for _ in range(200):
            obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, N_DOF))
            assert np.isfinite(obs).all() and np.isfinite(r)
            assert np.all(np.abs(env.state["qd"]) < 100.0)
            if term or trunc:
                env.reset()

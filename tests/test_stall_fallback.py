"""The stall rule (`envs.creature.kernels.carry_on`) on a recorded interval whose ROSW steps crawl: after
STALL_STEPS steps RK4 steps of 0.5 ms finish it, it is counted (the env's ``physics.fallbacks``, the model's
``stats[3]``), and the state it ends in is the converged one. The interval (tests/data/stall_leaves_v2.json)
is the first step of AmphibianHuntLeaves-v2 from seed 10000 under the servo's first action: two tongue
coordinates rest on their lower limits with a velocity of 3e-27 pointing inward, so the hold-in-step rule
(which wants a resting velocity <= 0) does not hold them and each step's event at their limit cuts it to
H_MIN (docs/model.md, "Integration and joint limits")."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers the ids)
from envs.creature import CreatureModel
from envs.creature import kernels as K

CASE = json.loads((Path(__file__).parent / "data" / "stall_leaves_v2.json").read_text())


def _floats(key: str) -> np.ndarray:
    return np.array([float.fromhex(x) for x in CASE[key]])


def _model() -> CreatureModel:
    return CreatureModel(gym.make(CASE["env"]).unwrapped.config.creature)


def test_a_crawling_interval_is_finished_by_rk4_and_counted():
    m = _model()
    q, qd, tau = _floats("q"), _floats("qd"), _floats("tau")
    stats = np.zeros(4)
    q1, qd1 = m.step(q, qd, tau, dt=0.02, n_substeps=40, method="rosw", tol=1e-4, stats=stats)
    assert stats[3] == 1  # handed to RK4 once
    assert K.STALL_STEPS <= stats[0] < 1.1 * K.STALL_STEPS  # then RK4's steps (events cut some of them short)
    # the converged state: RK4 at 0.1 ms from the same start, within v1's per-step accuracy
    q_ref, qd_ref = m.step(q, qd, tau, dt=0.02, n_substeps=200, method="rk4")
    assert np.linalg.norm(m.tip_position(q1) - m.tip_position(q_ref)) < 1e-4  # m
    assert np.all(np.isfinite(qd1))
    three = np.zeros(3)  # the (3,) counters leave the fallbacks out
    m.step(q, qd, tau, dt=0.02, n_substeps=40, method="rosw", tol=1e-4, stats=three)
    assert np.array_equal(three, stats[:3])


def test_the_env_counts_the_interval_it_hands_to_rk4():
    env = gym.make(CASE["env"])
    env.reset(seed=CASE["seed"])
    state = env.unwrapped.state
    assert np.array_equal(state["q"], _floats("q")), "the recorded start is no longer this reset's"
    env.step(np.array(CASE["action"], dtype=np.float32))
    physics = state["physics"]
    assert physics["fallbacks"] == 1
    steps = physics["steps"]
    assert steps >= K.STALL_STEPS
    env.step(np.zeros(7, np.float32))  # the next interval starts anew in ROSW
    assert state["physics"]["fallbacks"] == 1
    assert state["physics"]["steps"] - steps < 100
    env.reset(seed=CASE["seed"] + 1)
    assert env.unwrapped.state["physics"]["fallbacks"] == 0  # a reset clears the episode's counters


HOLDS = json.loads((Path(__file__).parent / "data" / "stall_rk4_holds_v1.json").read_text())


def test_an_interval_whose_holds_chatter_is_rescued_not_an_error():
    """Five coordinates rest on their limits (tests/data/stall_rk4_holds_v1.json: a deterministic PPO policy's
    state in a training run's evaluation on standard); every RK4 step finds a lift-off 3e-4 of the way in and
    is cut there, 100,000 times. The interval used to end in STALLED; past MAX_STEPS its holds are kept to
    its end (RK4_HELD), and the state is the converged one: the same as at 80 and 200 substeps and as ROSW's."""
    m = CreatureModel(gym.make(HOLDS["env"]).unwrapped.config.creature)
    q, qd, tau = (np.array([float.fromhex(x) for x in HOLDS[k]]) for k in ("q", "qd", "tau"))
    ends = {}
    for name, kw in (("rk4", {}), ("rk4_200", {"n_substeps": 200}), ("rosw", {"method": "rosw", "tol": 1e-4})):
        stats = np.zeros(4)
        ends[name], _ = m.step(q, qd, tau, dt=0.02, **{"method": "rk4", **kw}, stats=stats)
        if name == "rk4":
            assert K.MAX_STEPS < stats[0] < K.MAX_STEPS + 100  # the crawl, then a few held steps
    for name in ("rk4", "rosw"):
        assert np.linalg.norm(m.tip_position(ends[name]) - m.tip_position(ends["rk4_200"])) < 1e-9  # m
    assert np.all((m.q_lower <= ends["rk4"]) & (ends["rk4"] <= m.q_upper))

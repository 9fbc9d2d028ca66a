"""Fixed-step integration: energy behaviour and joint limits.

There is no energy guard: the integrator is converged (tests/test_physics_convergence.py), so energy
errors are RK4 truncation, about 1e-9 of the energy per 0.5 ms substep at these speeds; the bounds below
allow that and no more."""

import numpy as np
from conftest import random_states

from envs.creature import Q_REST, CreatureModel
from envs.creature.params import N_DOF


def dry(model: CreatureModel, **changes) -> CreatureModel:
    """No water, no joint damping: nothing takes energy but impacts."""
    return CreatureModel(model.params.replace(water_density=0.0, joint_damping=(0.0,) * N_DOF, **changes))


def run(model, q, qd, tau, steps, **kw):
    energies = [model.total_energy(q, qd)]
    traj = [q]
    for _ in range(steps):
        q, qd = model.step(q, qd, tau, **kw)
        energies.append(model.total_energy(q, qd))
        traj.append(q)
    return np.array(traj), np.array(energies)


def test_free_fall_with_swinging_tongue_conserves_energy(model):
    m = dry(model)
    q, qd = random_states(m, 4, seed=30)
    _, E = run(m, q, qd, np.zeros(N_DOF), 500, limits=False)  # 500 x 0.02 s = 10 s
    scale = np.maximum(np.abs(E[0]), np.abs(E - E[0]).max(axis=0) * 0 + model.energy(q, qd)[0])
    drift = np.abs(E - E[0]).max(axis=0) / np.maximum(scale, np.abs(E).max(axis=0))
    assert drift.max() < 1e-4


def test_weightless_tongue_spin_conserves_energy(model):
    """Without gravity all energy is the tongue's kinetic energy: the strict version of the check."""
    m = dry(model, gravity=0.0)
    q, qd = random_states(m, 4, seed=31)
    _, E = run(m, q, qd, np.zeros(N_DOF), 500, limits=False)
    assert (np.abs(E - E[0]).max(axis=0) / E[0]).max() < 1e-4


def test_drag_without_input_never_raises_energy(model):
    q, qd = random_states(model, 8, seed=32)
    qd *= 3.0
    _, E = run(model, q, qd, np.zeros(N_DOF), 300)
    rises = np.diff(E, axis=0)
    assert rises.max() <= 1e-7 * np.abs(E).max()  # truncation only
    assert (E[-1] < E[0]).all()


def test_limits_hold_under_random_torques_without_nan(model):
    rng = np.random.default_rng(33)
    B = 16
    q = np.tile(Q_REST, (B, 1))
    qd = np.zeros((B, N_DOF))
    scale = np.array([3.0, 3.0, 3.0, 2e-3, 0.1, 2e-4, 0.1])  # strong enough to hit every limit
    lo, hi = model.q_lower, model.q_upper
    hit_lo, hit_hi = np.zeros(N_DOF, bool), np.zeros(N_DOF, bool)
    for _ in range(600):
        q, qd = model.step(q, qd, rng.uniform(-1, 1, (B, N_DOF)) * scale)
        assert np.isfinite(q).all() and np.isfinite(qd).all()
        assert (q >= lo - 1e-12).all() and (q <= hi + 1e-12).all()
        hit_lo |= (q <= lo + 1e-9).any(axis=0)
        hit_hi |= (q >= hi - 1e-9).any(axis=0)
    assert hit_lo[[0, 3, 4, 6]].all() and hit_hi[[0, 4, 6]].all()  # the test really reached limits


def test_limit_impacts_never_inject_energy(model):
    m = dry(model)
    q, qd = random_states(m, 32, seed=34)
    qd *= 5.0  # fast: most of them hit some limit within the second
    traj, E = run(m, q, qd, np.zeros(N_DOF), 50)
    hits = ((traj <= m.q_lower + 1e-12) | (traj >= m.q_upper - 1e-12)).any(axis=(0, 2))
    assert hits.sum() >= 16
    rise = np.diff(E, axis=0).max()
    assert rise <= 1e-7 * np.abs(E).max()  # truncation only


def test_input_work_bounds_the_energy_gain(model):
    """With tau constant over a step, E_after <= E_before + tau . dq (drag and impacts only take)."""
    q, qd = random_states(model, 16, seed=35)
    tau = np.random.default_rng(36).normal(scale=[1, 1, 1, 1e-3, 0.05, 1e-4, 0.05], size=(16, N_DOF))
    for _ in range(50):
        E0 = model.total_energy(q, qd)
        qn, qdn = model.step(q, qd, tau, n_substeps=1, dt=0.0005)
        work = np.einsum("bi,bi->b", tau, qn - q)
        assert (model.total_energy(qn, qdn) <= E0 + work + 1e-7 * np.abs(E0)).all()
        q, qd = qn, qdn


def test_body_dropped_on_the_floor_stops_there(model):
    m = dry(model)
    q = np.array(Q_REST)
    q[0] = m.q_lower[0] + 0.001
    q, qd = m.step(q, np.array([-0.5, 0, 0, 0, 0, 0, 0]), np.zeros(N_DOF))
    assert q[0] == m.q_lower[0]
    assert abs(qd[0]) < 0.2  # plastic: at most the speed regained by falling since the impact

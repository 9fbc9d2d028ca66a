"""`CreatureModel`: the creature's kinematics and Lagrange-Euler dynamics, single state or batched.

Every method takes one state ``(7,)`` or a batch ``(..., 7)`` (q, qd and tau broadcast against each other)
and returns matching shapes. Coordinates q = (q1, q2, q3, q5, q6, q7, q8), see `envs.creature.table`.
Textbook names follow Fu, Gonzalez & Lee and Robotics Toolbox: ``mass_matrix`` (D), ``coriolis`` (C),
``gravity`` (g), ``forward_dynamics`` / ``inverse_dynamics`` and ``energy``.
"""

from __future__ import annotations

import numpy as np

from . import kernels as K
from .params import N_DOF, CreatureParams, seed_report_params
from .table import JOINT_NAMES, JOINTS, JointInfo


def _states(name: str, x: object, size: int = N_DOF) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape (..., {size})") from exc
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise ValueError(f"{name} must have shape (..., {size}), got {arr.shape}")
    return arr


_ONE = (N_DOF,)
METHODS = {"rk4": K.RK4, "rosw": K.ROSW}  # `CreatureModel.step`'s integrators


def _check_finite(**arrays: np.ndarray) -> None:
    for name, arr in arrays.items():
        if not np.isfinite(arr).all():
            raise ValueError(f"{name} contains NaN or inf")


def _flow(flow: object, batch: tuple[int, ...]) -> np.ndarray:
    """The water's velocity (m/s, world frame) per state: None is still water; (3,) or (..., 3) broadcasts
    over the states' batch shape. Returns a contiguous (B, 3) array."""
    if flow is None:
        return np.zeros((int(np.prod(batch, dtype=int)), 3))
    arr = _states("flow", flow, 3)
    _check_finite(flow=arr)
    try:
        arr = np.broadcast_to(arr, (*batch, 3))
    except ValueError as exc:
        raise ValueError(f"flow's shape {arr.shape} does not broadcast to the states' {(*batch, 3)}") from exc
    return np.ascontiguousarray(arr.reshape(-1, 3))


def _flat(*arrays: np.ndarray) -> tuple[tuple[int, ...], list[np.ndarray]]:
    """Broadcast (..., 7) arrays together; return the batch shape and contiguous (B, 7) views."""
    if len(arrays) > 1:
        try:
            arrays = np.broadcast_arrays(*arrays)
        except ValueError as exc:
            shapes = ", ".join(str(a.shape) for a in arrays)
            raise ValueError(f"state shapes do not broadcast: {shapes}") from exc
    batch = arrays[0].shape[:-1]
    return batch, [np.ascontiguousarray(a.reshape(-1, N_DOF)) for a in arrays]


class CreatureModel:
    """The creature's rigid-body model plus its water terms.

    ``CreatureModel(params=None)`` uses the frog-sized defaults of `CreatureParams`.
    """

    n_dof: int = N_DOF
    joint_names: tuple[str, ...] = JOINT_NAMES
    joints: tuple[JointInfo, ...] = JOINTS

    def __init__(self, params: CreatureParams | None = None) -> None:
        if params is None:
            params = CreatureParams()
        if not isinstance(params, CreatureParams):
            raise ValueError(f"params must be a CreatureParams, got {type(params).__name__}")
        self.params = params
        self._body = K.body_record(params)  # what every kernel reads (armature: muscles' plus added mass)
        self._water = params.has_water
        self.q_lower = np.asarray(params.q_lower, dtype=np.float64)
        self.q_upper = np.asarray(params.q_upper, dtype=np.float64)

    def __repr__(self) -> str:
        p = self.params
        return (f"CreatureModel(n_dof={self.n_dof}, m1={p.m1} kg, m2={p.m2} kg, a4={p.a4} m, "
                f"water={'on' if self._water else 'off'})")

    # ---------------- kinematics ----------------
    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        """Tongue-tip pose ^0A_8 (the report's A8_0), shape (..., 4, 4), metres."""
        q = _states("q", q)
        _check_finite(q=q)
        batch, (Q,) = _flat(q)
        out = np.empty((Q.shape[0], 4, 4))
        K.batch_fk(Q, self._body, out)
        return out.reshape(*batch, 4, 4)

    def tip_position(self, q: np.ndarray) -> np.ndarray:
        """World position of the tongue tip, (..., 3), metres."""
        return self.forward_kinematics(q)[..., :3, 3]

    def tip_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian of the tip, (..., 6, 7): rows (v; omega) in the world frame."""
        q = _states("q", q)
        _check_finite(q=q)
        batch, (Q,) = _flat(q)
        out = np.empty((Q.shape[0], 6, N_DOF))
        K.batch_tip_jacobian(Q, self._body, out)
        return out.reshape(*batch, 6, N_DOF)

    def mass_points(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions (..., 2, 3) and translational Jacobians (..., 2, 3, 7) of body and tip."""
        q = _states("q", q)
        _check_finite(q=q)
        batch, (Q,) = _flat(q)
        pos = np.empty((Q.shape[0], 2, 3))
        jac = np.empty((Q.shape[0], 2, 3, N_DOF))
        K.batch_mass_points(Q, self._body, pos, jac)
        return pos.reshape(*batch, 2, 3), jac.reshape(*batch, 2, 3, N_DOF)

    # ---------------- dynamics terms ----------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """D(q) (with armature on its diagonal), (..., 7, 7)."""
        q = _states("q", q)
        _check_finite(q=q)
        batch, (Q,) = _flat(q)
        out = np.empty((Q.shape[0], N_DOF, N_DOF))
        K.batch_inertia(Q, self._body, out)
        return out.reshape(*batch, N_DOF, N_DOF)

    inertia = mass_matrix  # Robotics Toolbox's name

    def coriolis(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, qd) from the Christoffel symbols of D, (..., 7, 7); C @ qd is the Coriolis force."""
        q, qd = _states("q", q), _states("qd", qd)
        _check_finite(q=q, qd=qd)
        batch, (Q, QD) = _flat(q, qd)
        out = np.empty((Q.shape[0], N_DOF, N_DOF))
        K.batch_coriolis(Q, QD, self._body, out)
        return out.reshape(*batch, N_DOF, N_DOF)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity load g(q) = dP/dq, (..., 7), N or N m."""
        q = _states("q", q)
        _check_finite(q=q)
        batch, (Q,) = _flat(q)
        out = np.empty((Q.shape[0], N_DOF))
        K.batch_gravity(Q, self._body, out)
        return out.reshape(*batch, N_DOF)

    gravload = gravity  # Robotics Toolbox's name

    def water_force(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Generalized buoyancy + drag force, (..., 7). Zero when the model has no water terms."""
        return self._water_terms(q, qd)[0]

    def water_potential(self, q: np.ndarray) -> np.ndarray:
        """Potential energy of buoyancy, -F_b z_body, (...,), J."""
        q = _states("q", q)
        return self._water_terms(q, np.zeros_like(q))[1]

    def _water_terms(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, qd = _states("q", q), _states("qd", qd)
        _check_finite(q=q, qd=qd)
        batch, (Q, QD) = _flat(q, qd)
        force = np.empty((Q.shape[0], N_DOF))
        pot = np.empty(Q.shape[0])
        K.batch_water(Q, QD, self._body, force, pot)
        return force.reshape(*batch, N_DOF), pot.reshape(batch)

    # ---------------- equations of motion ----------------
    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """tau = D(q) qdd + C(q, qd) qd + g(q) (rigid body, no water terms), (..., 7)."""
        q, qd, qdd = _states("q", q), _states("qd", qd), _states("qdd", qdd)
        _check_finite(q=q, qd=qd, qdd=qdd)
        batch, (Q, QD, QDD) = _flat(q, qd, qdd)
        D = np.empty((Q.shape[0], N_DOF, N_DOF))
        h = np.empty((Q.shape[0], N_DOF))
        K.batch_inertia(Q, self._body, D)
        K.batch_bias(Q, QD, self._body, h)
        return (np.einsum("bij,bj->bi", D, QDD) + h).reshape(*batch, N_DOF)

    rne = inverse_dynamics

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """qdd = D(q)^-1 (tau - C(q, qd) qd - g(q)) (rigid body, no water terms), (..., 7)."""
        if type(q) is type(qd) is type(tau) is np.ndarray and q.shape == qd.shape == tau.shape == _ONE:
            try:
                return K.forward_dynamics_one(q, qd, tau, self._body)
            except ValueError:
                pass  # the batched path below names the argument and the batch index
        return self._forward(q, qd, tau, water=False)

    accel = forward_dynamics  # Robotics Toolbox's name

    def forward_dynamics_wet(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray,
                             flow: np.ndarray | None = None) -> np.ndarray:
        """As `forward_dynamics`, with buoyancy and drag added to tau; ``flow`` (3,) or (..., 3), m/s: the
        water's velocity (a current), which the drag acts relative to (None: still water)."""
        return self._forward(q, qd, tau, water=self._water, flow=flow)

    def _forward(self, q: object, qd: object, tau: object, water: bool, flow: object = None) -> np.ndarray:
        q, qd, tau = _states("q", q), _states("qd", qd), _states("tau", tau)
        batch, (Q, QD, TAU) = _flat(q, qd, tau)
        out = np.empty_like(Q)
        status, idx = K.batch_forward_dynamics(Q, QD, TAU, self._body, water, _flow(flow, batch), out)
        self._raise(status, idx, Q, QD, TAU)
        return out.reshape(*batch, N_DOF)

    def energy(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(kinetic, gravitational potential) energy in J, each (...,). Buoyancy: `water_potential`."""
        q, qd = _states("q", q), _states("qd", qd)
        _check_finite(q=q, qd=qd)
        batch, (Q, QD) = _flat(q, qd)
        out = np.empty((Q.shape[0], 2))
        K.batch_energy(Q, QD, self._body, out)
        return out[:, 0].reshape(batch), out[:, 1].reshape(batch)

    def total_energy(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Kinetic + gravitational + buoyancy potential, J: what drag can only decrease."""
        kin, pot = self.energy(q, qd)
        return kin + pot + self.water_potential(q)

    # ---------------- simulation ----------------
    def step(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        tau: np.ndarray,
        dt: float = 0.02,
        n_substeps: int = 40,
        *,
        water: bool = True,
        limits: bool = True,
        flow: np.ndarray | None = None,
        method: str = "rk4",
        tol: float = 2e-5,
        stats: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, qd) by ``dt`` seconds with tau held constant: ``method`` "rk4", in ``n_substeps``
        classical RK4 steps (v1); "rosw", in error-controlled ROS34PW2 steps whose error estimate stays within
        ``tol`` (m at the tip; the first step dt / n_substeps). ``stats`` (3,) or (4,) float64, if given, adds
        the steps taken, the forward-dynamics evaluations, the rejected steps and (4,) the states whose ROSW
        steps crawled so long that RK4 steps of 0.5 ms finished their interval (`kernels.carry_on`).

        ``water`` adds buoyancy and drag (when the params have them), the drag relative to the water's
        velocity ``flow`` (3,) or (..., 3), m/s, held over dt (a current; None: still water); ``limits``
        enforces the joint limits,
        each contact located inside its substep and resolved by a plastic impact that never adds energy
        (see docs/model.md). The env integrates the same way (`HuntConfig.physics_substeps`).
        """
        if not (isinstance(dt, int | float) and np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
        if not (isinstance(n_substeps, int | np.integer) and n_substeps >= 1):
            raise ValueError(f"n_substeps must be an integer >= 1, got {n_substeps!r}")
        if method not in METHODS:
            raise ValueError(f"method must be one of {tuple(METHODS)}, got {method!r}")
        if not (isinstance(tol, int | float) and 1e-12 <= tol <= 1e-2):
            raise ValueError(f"tol must be a number of metres in [1e-12, 1e-2], got {tol!r}")
        if stats is None:
            stats = np.zeros(3)
        elif not (isinstance(stats, np.ndarray) and stats.shape in ((3,), (4,)) and stats.dtype == np.float64):
            raise ValueError("stats must be a (3,) or (4,) float64 array (steps, evaluations, rejected[, fallbacks])")
        if flow is not None and not (water and self._water):
            raise ValueError("flow needs water=True and a creature with water terms (the drag it acts through)")
        q, qd, tau = _states("q", q), _states("qd", qd), _states("tau", tau)
        batch, (Q, QD, TAU) = _flat(q, qd, tau)
        q_out, qd_out = Q.copy(), QD.copy()  # integrated in place
        status, idx = K.batch_integrate(q_out, qd_out, TAU, self._body, bool(water and self._water), bool(limits),
                                        float(dt), int(n_substeps), _flow(flow, batch), METHODS[method], float(tol),
                                        stats)
        self._raise(status, idx, Q, QD, TAU)
        return q_out.reshape(*batch, N_DOF), qd_out.reshape(*batch, N_DOF)

    @staticmethod
    def _raise(status: int, idx: int, Q: np.ndarray, QD: np.ndarray, TAU: np.ndarray) -> None:
        if status == K.OK:
            return
        if status == K.NONFINITE:
            for name, arr in (("q", Q), ("qd", QD), ("tau", TAU)):
                if not np.isfinite(arr[idx]).all():
                    raise ValueError(f"{name} contains NaN or inf (batch index {idx})")
            raise ValueError(f"the state became NaN or inf while integrating (batch index {idx})")
        if status == K.STALLED:
            raise ValueError(f"the integrator stalled (over {2 * K.MAX_STEPS} steps) at batch index {idx} "
                             f"(q = {Q[idx].tolist()}, qd = {QD[idx].tolist()}, tau = {TAU[idx].tolist()})")
        raise ValueError(
            f"mass matrix D(q) is singular at batch index {idx} (q = {Q[idx].tolist()}); the report's "
            f"mass model is singular at every q (its two point masses cannot fix {N_DOF} coordinates) unless the "
            "jaw and tongue coordinates carry armature"
        )


def seed_report_model() -> CreatureModel:
    """The report's model: point masses m1 (body) and m2 (tip), no armature, no buoyancy, no drag."""
    return CreatureModel(seed_report_params())

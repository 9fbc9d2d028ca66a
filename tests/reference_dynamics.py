"""Direct numeric Lagrange-Euler formulas (Fu, Gonzalez & Lee), one state at a time: the test reference.

Nothing here is symbolic or generated; it evaluates the textbook sums with numpy so that the generated
kernels can be checked against an independent implementation of the same equations::

    U_ij   = ^0A_{j-1} Q_j ^{j-1}A_i
    U_ijk  = dU_ij/dq_k  (the product with Q_j and Q_k inserted in row order)
    D_ik   = sum_j Tr(U_jk J_j U_ji^T),  dD_ik/dq_m = sum_j Tr(U_jkm J_j U_ji^T) + Tr(U_jk J_j U_jim^T)
    g_i    = -sum_j m_j g^T U_ji rbar_j
    C_ik   = sum_m (dD_ik/dq_m + dD_im/dq_k - dD_km/dq_i) qd_m / 2
"""

from __future__ import annotations

import numpy as np

from envs.creature.dh import DHTable, link_transforms

Q_REV = np.array([[0.0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
Q_PRIS = np.array([[0.0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]])


class ReferenceDynamics:
    """Textbook evaluation of FK, Jacobian, D, C, g and P for a `DHTable` at one state."""

    def __init__(self, table: DHTable, params: dict[str, float]) -> None:
        self.table = table
        self.params = dict(params)
        self.rows = [i + 1 for i in table.moving]  # 1-based DH row of each coordinate
        self.Q = [Q_PRIS if table.joints[r - 1].kind == "P" else Q_REV for r in self.rows]

    def _chain(self, q: np.ndarray) -> list[list[np.ndarray]]:
        links = link_transforms(self.table, q, self.params)
        n = self.table.n_frames
        chain = [[np.eye(4)] * (n + 1) for _ in range(n + 1)]
        for a in range(n + 1):
            for b in range(a + 1, n + 1):
                chain[a][b] = chain[a][b - 1] @ links[b - 1]
        return chain

    def _U(self, chain, i: int, j: int) -> np.ndarray:
        rj = self.rows[j]
        if rj > i:
            return np.zeros((4, 4))
        return chain[0][rj - 1] @ self.Q[j] @ chain[rj - 1][i]

    def _U2(self, chain, i: int, j: int, k: int) -> np.ndarray:
        rj, rk = self.rows[j], self.rows[k]
        if rj > i or rk > i:
            return np.zeros((4, 4))
        (ra, qa), (rb, qb) = sorted([(rj, self.Q[j]), (rk, self.Q[k])], key=lambda t: t[0])
        return chain[0][ra - 1] @ qa @ chain[ra - 1][rb - 1] @ qb @ chain[rb - 1][i]

    def _masses(self):
        for mp in self.table.masses:
            m, inertia = self.params[mp.mass], self.params[mp.inertia]
            yield mp.frame, m, np.diag([inertia / 2, inertia / 2, inertia / 2, m])

    def forward_kinematics(self, q: np.ndarray) -> np.ndarray:
        return self._chain(q)[0][self.table.n_frames]

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        chain, n = self._chain(q), len(self.rows)
        D = np.zeros((n, n))
        for frame, _, J in self._masses():
            U = [self._U(chain, frame, k) for k in range(n)]
            for i in range(n):
                for k in range(n):
                    D[i, k] += np.trace(U[k] @ J @ U[i].T)
        return D

    def mass_matrix_derivative(self, q: np.ndarray) -> np.ndarray:
        """dD[i, k, m] = dD_ik / dq_m."""
        chain, n = self._chain(q), len(self.rows)
        dD = np.zeros((n, n, n))
        for frame, _, J in self._masses():
            U = [self._U(chain, frame, k) for k in range(n)]
            for i in range(n):
                for k in range(n):
                    for m in range(n):
                        dD[i, k, m] += np.trace(self._U2(chain, frame, k, m) @ J @ U[i].T)
                        dD[i, k, m] += np.trace(U[k] @ J @ self._U2(chain, frame, i, m).T)
        return dD

    def coriolis(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        dD = self.mass_matrix_derivative(q)
        c = 0.5 * (dD + dD.transpose(0, 2, 1) - dD.transpose(2, 0, 1))  # c[i,k,m]
        return np.einsum("ikm,m->ik", c, qd)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        chain, n = self._chain(q), len(self.rows)
        gvec = np.array([0.0, 0.0, -self.params["gravity"], 0.0])
        rbar = np.array([0.0, 0.0, 0.0, 1.0])
        g = np.zeros(n)
        for frame, m, _ in self._masses():
            for i in range(n):
                g[i] -= m * gvec @ self._U(chain, frame, i) @ rbar
        return g

    def potential(self, q: np.ndarray) -> float:
        chain = self._chain(q)
        return sum(m * self.params["gravity"] * chain[0][f][2, 3] for f, m, _ in self._masses())

    def frame_jacobian(self, q: np.ndarray, frame: int) -> np.ndarray:
        """Geometric Jacobian (6, n) of the origin of ``frame`` (1-based): z_{j-1} x (p - p_{j-1})."""
        chain, n = self._chain(q), len(self.rows)
        p = chain[0][frame][:3, 3]
        J = np.zeros((6, n))
        for k, r in enumerate(self.rows):
            if r > frame:
                continue
            z, o = chain[0][r - 1][:3, 2], chain[0][r - 1][:3, 3]
            if self.table.joints[r - 1].kind == "P":
                J[:3, k] = z
            else:
                J[:3, k] = np.cross(z, p - o)
                J[3:, k] = z
        return J

    def mass_matrix_from_jacobians(self, q: np.ndarray) -> np.ndarray:
        """The Jacobian route: sum over mass points of m Jv^T Jv + Jw^T I Jw (isotropic I)."""
        n = len(self.rows)
        D = np.zeros((n, n))
        for mp in self.table.masses:
            J = self.frame_jacobian(q, mp.frame)
            D += self.params[mp.mass] * J[:3].T @ J[:3] + self.params[mp.inertia] * J[3:].T @ J[3:]
        return D

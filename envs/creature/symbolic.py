"""Symbolic Lagrange-Euler derivation for any DH table, after Fu, Gonzalez & Lee (1987), chapter 3.

For frames i = 1..n and coordinates j (each attached to one DH row)::

    U_ij  = d(^0A_i)/dq_j = ^0A_{j-1} Q_j ^{j-1}A_i        (0 when row j lies after frame i)
    D_ik  = sum_j Tr(U_jk J_j U_ji^T)                      (J_j: pseudo-inertia of link j)
    g_i   = -sum_j m_j g^T U_ji rbar_j                     (g = (0, 0, -gravity, 0), rbar_j = (0,0,0,1))
    c_ikm = (dD_ik/dq_m + dD_im/dq_k - dD_km/dq_i) / 2     (Christoffel symbols of the first kind)
    C_ik  = sum_m c_ikm qd_m                               so that C(q, qd) qd is the Coriolis force.

`seed_report_symbolic()` reruns the report's own MATLAB derivation (8 coordinates, a4 = 10,
gravity = 981/100, joint 4 treated as revolute as in its ``isPrismatic`` vector).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .dh import DHTable
from .table import CREATURE_DH

Q_REV = sp.Matrix([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
Q_PRIS = sp.Matrix([[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]])


def _dh(theta: sp.Expr, d: sp.Expr, a: sp.Expr, alpha: sp.Expr) -> sp.Matrix:
    ct, st, ca, sa = sp.cos(theta), sp.sin(theta), sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix([
        [ct, -ca * st, sa * st, a * ct],
        [st, ca * ct, -sa * ct, a * st],
        [0, sa, ca, d],
        [0, 0, 0, 1],
    ])


@dataclass
class SymbolicDynamics:
    """Everything derived from one DH table. Indices of lists are 0-based frames or coordinates."""

    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    params: dict[str, sp.Symbol]
    links: list[sp.Matrix]  # ^{i-1}A_i
    frames: list[sp.Matrix]  # ^0A_i
    D: sp.Matrix
    g: sp.Matrix
    potential: sp.Expr
    christoffel: list[sp.Matrix]  # christoffel[i][k, m] = c_ikm
    C: sp.Matrix
    tip: sp.Matrix  # ^0A_n
    tip_jacobian: sp.Matrix  # (6, n_coords), rows (v; omega)
    mass_positions: list[sp.Matrix]  # (3, 1) per mass point
    mass_jacobians: list[sp.Matrix]  # (3, n_coords) per mass point


def derive(
    table: DHTable,
    *,
    report_joint_coordinates: bool = False,
    values: dict[str, sp.Expr] | None = None,
) -> SymbolicDynamics:
    """Derive FK, Jacobians and D, C, g for ``table``.

    ``report_joint_coordinates`` reproduces the report's treatment of fixed rows: they get a coordinate
    (q4) that does not appear in any transform, but whose ``U`` uses Q_rev as if it were revolute.
    ``values`` substitutes numbers for named parameters (the report's a4 = 10, gravity = 981/100).
    """
    values = values or {}
    params = {name: sp.Symbol(name, real=True) for name in table.parameters}

    def length(v: float | str) -> sp.Expr:
        if isinstance(v, str):
            return values.get(v, params[v])
        return sp.nsimplify(v)

    coord_rows = [i for i, j in enumerate(table.joints) if report_joint_coordinates or j.kind != "F"]
    q = tuple(sp.Symbol(table.joints[i].name, real=True) for i in coord_rows)
    qd = tuple(sp.Symbol(f"{table.joints[i].name}d", real=True) for i in coord_rows)
    row_coord = {row: k for k, row in enumerate(coord_rows)}

    links = []
    for i, jt in enumerate(table.joints):
        theta = sp.pi * sp.nsimplify(jt.theta_deg) / 180
        d = length(jt.d)
        if jt.kind == "R":
            theta = theta + q[row_coord[i]]
        elif jt.kind == "P":
            d = d + q[row_coord[i]]
        links.append(_dh(theta, d, length(jt.a), sp.pi * sp.nsimplify(jt.alpha_deg) / 180))

    n = table.n_frames
    # chain[a][b] = ^aA_b for 0 <= a <= b <= n
    chain = [[None] * (n + 1) for _ in range(n + 1)]
    for a in range(n + 1):
        chain[a][a] = sp.eye(4)
        for b in range(a + 1, n + 1):
            chain[a][b] = chain[a][b - 1] * links[b - 1]
    frames = [chain[0][i] for i in range(1, n + 1)]

    def U(frame: int, coord: int) -> sp.Matrix:
        """d ^0A_frame / dq_coord (frame 1-based)."""
        row = coord_rows[coord] + 1  # 1-based row of that coordinate
        if row > frame:
            return sp.zeros(4, 4)
        Qj = Q_PRIS if table.joints[row - 1].kind == "P" else Q_REV
        return chain[0][row - 1] * Qj * chain[row - 1][frame]

    nc = len(q)
    gravity = values.get("gravity", params["gravity"])
    D = sp.zeros(nc, nc)
    g = sp.zeros(nc, 1)
    potential = sp.Integer(0)
    mass_positions, mass_jacobians = [], []
    for mp in table.masses:
        m, inertia = params[mp.mass], params[mp.inertia]
        Jdiag = (inertia / 2, inertia / 2, inertia / 2, m)
        Us = [U(mp.frame, k) for k in range(nc)]
        for i in range(nc):
            for k in range(i, nc):
                tr = sum(Us[k][r, c] * Jdiag[c] * Us[i][r, c] for r in range(4) for c in range(4))
                D[i, k] += tr
            g[i] += m * gravity * Us[i][2, 3]
        pos = frames[mp.frame - 1][:3, 3]
        potential += m * gravity * pos[2]
        mass_positions.append(pos)
        mass_jacobians.append(pos.jacobian(q))
    for i in range(nc):
        for k in range(i, nc):
            D[i, k] = sp.simplify(D[i, k])
            D[k, i] = D[i, k]
        g[i] = sp.simplify(g[i])

    dD = [D.diff(qm) for qm in q]
    christoffel = []
    for i in range(nc):
        ci = sp.zeros(nc, nc)
        for k in range(nc):
            for m in range(nc):
                ci[k, m] = sp.simplify((dD[m][i, k] + dD[k][i, m] - dD[i][k, m]) / 2)
        christoffel.append(ci)
    C = sp.Matrix(nc, nc, lambda i, k: sum(christoffel[i][k, m] * qd[m] for m in range(nc)))

    tip = frames[-1]
    p = tip[:3, 3]
    Jv = p.jacobian(q)
    Jw = sp.zeros(3, nc)
    for k, row in enumerate(coord_rows):
        if table.joints[row].kind != "P":
            Jw[:, k] = chain[0][row][:3, 2]
    return SymbolicDynamics(
        q=q, qd=qd, params=params, links=links, frames=frames, D=D, g=g,
        potential=sp.expand(potential), christoffel=christoffel, C=C, tip=tip,
        tip_jacobian=Jv.col_join(Jw), mass_positions=mass_positions, mass_jacobians=mass_jacobians,
    )


@dataclass
class SeedReportSymbolic:
    """The report's 8-coordinate results: ^0A_8, D (8x8), g (8,), and its Christoffel matrices."""

    q: tuple[sp.Symbol, ...]  # q1..q8
    A08: sp.Matrix
    D: sp.Matrix
    g: sp.Matrix
    christoffel: list[sp.Matrix]  # christoffel[i] = C_{i+1}, entries c_ikm (with the factor 1/2)
    m1: sp.Symbol
    m2: sp.Symbol
    I1: sp.Symbol
    I2: sp.Symbol


def seed_report_symbolic() -> SeedReportSymbolic:
    """The report's own derivation: symbols q1..q8, m1, m2, I1, I2, a4 = 10, gravity = 9.81."""
    s = derive(
        CREATURE_DH,
        report_joint_coordinates=True,
        values={"a4": sp.Integer(10), "gravity": sp.Rational(981, 100)},
    )
    P = s.params
    return SeedReportSymbolic(
        q=s.q, A08=sp.simplify(s.tip), D=s.D, g=s.g, christoffel=s.christoffel,
        m1=P["m1"], m2=P["m2"], I1=P["I1"], I2=P["I2"],
    )

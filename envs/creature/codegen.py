"""Generate numba kernels from the symbolic Lagrange-Euler derivation.

Run ``python -m envs.creature.codegen`` (or ``make regen``) to rewrite ``_generated.py``; pass ``--check`` to
only compare. A test asserts that regenerating reproduces the committed file byte for byte, so the kernels
can never drift from the derivation. Each kernel handles one state and writes into a caller-owned output
array; the batched wrappers in ``kernels.py`` loop over states. The kernels read the creature's parameters by
name from one ``body`` record (`BODY_FIELDS`, which `envs.creature.kernels.BODY` holds): the table's parameters
(``body.m1``, ``body.a4``), the joint damping (``body.damping``), the armature (``body.arm``) and the water
arrays (``body.w``).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from .dh import DHTable
from .symbolic import SymbolicDynamics, derive
from .table import CREATURE_DH

GENERATED = Path(__file__).with_name("_generated.py")
W_ROWS = 4  # rows of the water array w: buoyancy, linear drag, quadratic drag, sphere radius


# the water's surface crossing: numba functions of envs/creature/water.py, called by the generated code
SUBMERGED_FRACTION = sp.Function("submerged_fraction")
SUBMERGED_HEIGHT = sp.Function("submerged_height")


class _Printer(PythonCodePrinter):
    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": True, "standard": "python3", "user_functions": {
            "submerged_fraction": "submerged_fraction", "submerged_height": "submerged_height"}})


def _kernel(
    name: str,
    args: str,
    doc: str,
    outputs: Sequence[tuple[str, sp.Expr]],
    sym: SymbolicDynamics,
    scalar: bool = False,
    inputs: dict[sp.Symbol, str] | None = None,
) -> str:
    """One numba kernel: reads q, qd, the body record's parameters by name (and ``inputs``: symbol ->
    source), cse, writes ``outputs``."""
    printer = _Printer()
    exprs = [e for _, e in outputs]
    subexprs, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), order="canonical")
    used = set().union(*(e.free_symbols for e in exprs)) if exprs else set()
    lines = ["@numba.njit(cache=True, error_model=\"numpy\")", f"def {name}({args}):", f'    """{doc}"""']
    for k, s in enumerate(sym.q):
        if s in used:
            lines.append(f"    {s.name} = q[{k}]")
    for k, s in enumerate(sym.qd):
        if s in used:
            lines.append(f"    {s.name} = qd[{k}]")
    for name, s in sym.params.items():
        if s in used:
            lines.append(f"    {s.name} = body.{name}")
    for s, src in (inputs or {}).items():
        if s in used:
            lines.append(f"    {s.name} = {src}")
    for lhs, rhs in subexprs:
        lines.append(f"    {lhs} = {printer.doprint(rhs)}")
    if scalar:
        lines.append(f"    return {', '.join(printer.doprint(r) for r in reduced)}")
    else:
        for (target, _), rhs in zip(outputs, reduced, strict=True):
            lines.append(f"    {target} = {printer.doprint(sp.sympify(rhs))}")
    return "\n".join(lines) + "\n"


def _water_symbols(sym: SymbolicDynamics, source: str = "body.w") -> tuple[list[tuple[sp.Symbol, ...]], dict]:
    """Per mass point: buoyancy force, linear and quadratic drag and sphere radius symbols, read from
    ``source``, a (W_ROWS, n_masses) array: the body record's ``w`` unless told."""
    syms, inputs = [], {}
    for b in range(len(sym.mass_positions)):
        row = tuple(sp.Symbol(f"w{r}_{b}", real=True) for r in range(W_ROWS))
        syms.append(row)
        inputs.update({t: f"{source}[{r}, {b}]" for r, t in enumerate(row)})
    return syms, inputs


def _damping(sym: SymbolicDynamics) -> tuple[sp.Matrix, dict]:
    """Joint damping B qd (the muscles' force-velocity slope, one coefficient per coordinate), read from the
    body record's ``damping`` field: body.damping[i] for coordinate i."""
    b = [sp.Symbol(f"b_{s.name}", real=True) for s in sym.q]
    inputs = {s: f"body.damping[{i}]" for i, s in enumerate(b)}
    return sp.Matrix([bi * v for bi, v in zip(b, sym.qd, strict=True)]), inputs


def bias_expr(sym: SymbolicDynamics) -> tuple[sp.Matrix, dict]:
    """h = C(q, qd) qd + g(q) + B qd: what the actuators must supply beyond D qdd."""
    damping, inputs = _damping(sym)
    return sym.C * sp.Matrix(sym.qd) + sym.g + damping, inputs


FLOW_SYMBOLS = tuple(sp.Symbol(f"flow_{i}", real=True) for i in range(3))  # the water's velocity, m/s (world)


def water_force_expr(sym: SymbolicDynamics, flow: bool = False) -> sp.Matrix:
    """Generalized buoyancy + drag force: sum_b J_b^T f_b (buoy_b e_z - (lin_b + quad_b |v_b|) v_b), with f_b
    the submerged fraction of mass point b's sphere at its height z_b. ``flow``: the water moves uniformly at
    `FLOW_SYMBOLS` (a current), so the drag acts on each point's velocity relative to it, v_b = J_b qd - u."""
    qd = sp.Matrix(sym.qd)
    total = sp.zeros(len(sym.q), 1)
    for J, pos, (wb, wl, wq, wr) in zip(sym.mass_jacobians, sym.mass_positions, _water_symbols(sym)[0],
                                        strict=True):
        v = J * qd - (sp.Matrix(FLOW_SYMBOLS) if flow else sp.zeros(3, 1))
        speed = sp.sqrt(sum(c**2 for c in v))
        F = SUBMERGED_FRACTION(pos[2], wr) * (-(wl + wq * speed) * v + sp.Matrix([0, 0, wb]))
        total += J.T * F
    return total


def _forward_dynamics_kernel(sym: SymbolicDynamics, locked: bool = False, wet: bool = False,
                             flow: bool = False) -> str:
    """Fused D, C qd + g and a straight-line LDL^T solve that skips D's structural zeros.

    The symbolic D tells which entries are identically zero; the factorization below tracks fill-in at
    generation time, so the generated solve does only the arithmetic this robot needs. ``locked`` emits
    the variant that holds the coordinates flagged in ``lock`` still: their rows and columns of D become
    the identity and their right-hand side zero, so the same solve gives the reduced system's answer.
    ``wet`` adds buoyancy and drag (the body record's w (W_ROWS, n_masses)) into the same common
    subexpressions; ``flow`` (with ``wet``) takes the drag relative to water moving at the argument flow (3,).
    """
    n = len(sym.q)
    bias, inputs = bias_expr(sym)
    if wet:
        bias = bias - water_force_expr(sym, flow)
        inputs = {**inputs, **_water_symbols(sym)[1]}
    if flow:
        inputs.update({u: f"flow[{i}]" for i, u in enumerate(FLOW_SYMBOLS)})
    nz = {(i, j) for i in range(n) for j in range(n) if sym.D[i, j] != 0}
    upper = [(i, j) for i in range(n) for j in range(i, n) if (i, j) in nz]
    outputs = [(f"d{i}_{j}", sym.D[i, j]) for i, j in upper] + [(f"h{i}", bias[i]) for i in range(n)]
    # reuse _kernel's cse + printing, without its decorator, def and docstring lines
    body = _kernel("_fd_terms", "q, qd, body", "", outputs, sym, inputs=inputs).splitlines()[3:]
    name = "forward_dynamics" + ("_wet" if wet else "") + ("_flow" if flow else "") + ("_locked" if locked else "")
    args = "q, qd, tau, body, " + ("flow, " if flow else "") + ("lock, " if locked else "") + "out"
    extra = (" Buoyancy and drag included." if wet else "") + (
        " Drag relative to water moving at flow (3,), m/s." if flow else "") + (
        " Coordinates with lock[i] get qdd_i = 0." if locked else "")
    lines = [
        "@numba.njit(cache=True, error_model=\"numpy\")",
        f"def {name}({args}):",
        f'    """qdd = D^-1 (tau - C qd - g - B qd), D += diag(body.arm); False if D is not positive definite.'
        f'{extra}"""',
        *body,
    ]
    for i in range(n):
        lines.append(f"    d{i}_{i} += body.arm[{i}]")
    if locked:
        for i in range(n):
            lines.append(f"    if lock[{i}]:")
            for a, b in upper:
                if i in (a, b):
                    lines.append(f"        d{a}_{b} = {'1.0' if a == b else '0.0'}")
            lines.append(f"        h{i} = tau[{i}]")
    lower: set[tuple[int, int]] = set()  # structurally non-zero L[i, k], i > k
    for j in range(n):
        terms = "".join(f" - L{j}_{k} * L{j}_{k} * D{k}" for k in range(j) if (j, k) in lower)
        lines.append(f"    D{j} = d{j}_{j}{terms}")
        lines.append(f"    if not D{j} > {1e-12!r} * d{j}_{j}:")
        lines.append("        return False")
        lines.append(f"    r{j} = 1.0 / D{j}")
        for i in range(j + 1, n):
            ks = [k for k in range(j) if (i, k) in lower and (j, k) in lower]
            if (i, j) not in nz and not ks:
                continue
            base = f"d{min(i, j)}_{max(i, j)}" if (i, j) in nz else "0.0"
            terms = "".join(f" - L{i}_{k} * L{j}_{k} * D{k}" for k in ks)
            lines.append(f"    L{i}_{j} = ({base}{terms}) * r{j}")
            lower.add((i, j))
    for i in range(n):
        terms = "".join(f" - L{i}_{k} * y{k}" for k in range(i) if (i, k) in lower)
        lines.append(f"    y{i} = tau[{i}] - h{i}{terms}")
    for i in reversed(range(n)):
        terms = "".join(f" - L{k}_{i} * x{k}" for k in range(i + 1, n) if (k, i) in lower)
        lines.append(f"    x{i} = y{i} * r{i}{terms}")
        lines.append(f"    out[{i}] = x{i}")
    lines.append("    return True")
    return "\n".join(lines) + "\n"


def _energy_kernel(sym: SymbolicDynamics) -> str:
    """Kinetic (1/2 qd^T (D + diag(body.arm)) qd) and potential (gravity + buoyancy, -buoy_b G(z_b)) energy,
    J; the buoyancy from the argument w, not the body record's (zeros give the dry energy)."""
    n = len(sym.q)
    qd = sp.Matrix(sym.qd)
    arm = [sp.Symbol(f"arm{i}", real=True) for i in range(n)]
    kinetic = sp.Rational(1, 2) * ((qd.T * sym.D * qd)[0, 0] + sum(a * v**2 for a, v in zip(arm, sym.qd,
                                                                                        strict=True)))
    water_syms, inputs = _water_symbols(sym, source="w")
    potential = sym.potential - sum(wb * SUBMERGED_HEIGHT(pos[2], wr)
                                    for (wb, _, _, wr), pos in zip(water_syms, sym.mass_positions, strict=True))
    inputs.update({a: f"body.arm[{i}]" for i, a in enumerate(arm)})
    return _kernel("energy", "q, qd, body, w", "(kinetic, potential) energy, J; buoyancy's potential via w.",
                   [("", kinetic), ("", potential)], sym, scalar=True, inputs=inputs)


def _matrix_outputs(M: sp.Matrix, target: str = "out") -> list[tuple[str, sp.Expr]]:
    return [(f"{target}[{i}, {j}]", M[i, j]) for i in range(M.rows) for j in range(M.cols)]


def _vector_outputs(v: sp.Matrix, target: str = "out") -> list[tuple[str, sp.Expr]]:
    return [(f"{target}[{i}]", v[i]) for i in range(len(v))]


def _body_fields(sym: SymbolicDynamics) -> list[tuple]:
    """The body record's fields the kernels read: the table's parameters, damping, arm, w."""
    n = len(sym.q)
    return ([(name, "f8") for name in sym.params]
            + [("damping", "f8", (n,)), ("arm", "f8", (n,)), ("w", "f8", (W_ROWS, len(sym.mass_positions)))])


def generate(table: DHTable = CREATURE_DH) -> str:
    """Source text of the generated module for ``table``."""
    sym = derive(table)
    n = len(sym.q)
    bias, damping_inputs = bias_expr(sym)
    masses: list[tuple[str, sp.Expr]] = []
    jac: list[tuple[str, sp.Expr]] = []
    for b, (pos, J) in enumerate(zip(sym.mass_positions, sym.mass_jacobians, strict=True)):
        masses += [(f"out[{b}, {i}]", pos[i]) for i in range(3)]
        jac += [(f"out[{b}, {i}, {k}]", J[i, k]) for i in range(3) for k in range(n)]
    header = f'''"""GENERATED FILE - do not edit by hand.

Generated by ``python -m envs.creature.codegen`` (``make regen``) from the DH table CREATURE_DH in
envs/creature/table.py, through the Lagrange-Euler derivation in envs/creature/symbolic.py, with sympy
{sp.__version__}. tests/test_codegen.py fails when this file differs from a fresh regeneration.

Coordinates q = ({", ".join(s.name for s in sym.q)}). Every kernel reads the creature's parameters by name
from ``body``, one record of the fields `BODY_FIELDS` (envs.creature.kernels.BODY): the table's PARAMETERS
({", ".join(sym.params)}), the joint damping b_q of each coordinate (``damping``), the armature on D's
diagonal (``arm``) and the water arrays (``w``: buoyancy, linear drag, quadratic drag and sphere radius of
each mass point). SI units.
"""

import math

import numba

from .water import submerged_fraction, submerged_height

N_DOF = {n}
N_MASSES = {len(sym.mass_positions)}
W_ROWS = {W_ROWS}
PARAMETERS = {tuple(sym.params)!r}
COORDINATES = {tuple(s.name for s in sym.q)!r}
# the body record's fields that these kernels read (numpy dtype spec)
BODY_FIELDS = {_body_fields(sym)!r}

'''
    kernels = [
        _kernel("fk", "q, body, out", "Tip pose ^0A_n, (4, 4).", _matrix_outputs(sym.tip), sym),
        _kernel("tip_jacobian", "q, body, out", "Geometric tip Jacobian, rows (v; omega), (6, n).",
                _matrix_outputs(sym.tip_jacobian), sym),
        _kernel("mass_matrix", "q, body, out", "Rigid-body inertia matrix D(q), (n, n).",
                _matrix_outputs(sym.D), sym),
        _kernel("coriolis", "q, qd, body, out", "Christoffel Coriolis matrix C(q, qd), (n, n).",
                _matrix_outputs(sym.C), sym),
        _kernel("gravity", "q, body, out", "Gravity load g(q) = dP/dq, (n,).",
                _vector_outputs(sym.g), sym),
        _kernel("bias", "q, qd, body, out", "C(q, qd) qd + g(q) + B qd (joint damping body.damping), (n,).",
                _vector_outputs(bias), sym, inputs=damping_inputs),
        _forward_dynamics_kernel(sym),
        _forward_dynamics_kernel(sym, locked=True),
        _forward_dynamics_kernel(sym, wet=True),
        _forward_dynamics_kernel(sym, locked=True, wet=True),
        _forward_dynamics_kernel(sym, wet=True, flow=True),
        _forward_dynamics_kernel(sym, locked=True, wet=True, flow=True),
        _energy_kernel(sym),
        _kernel("potential", "q, body", "Gravitational potential energy P(q), J.",
                [("", sym.potential)], sym, scalar=True),
        _kernel("mass_positions", "q, body, out", "World positions of the mass points, (n_masses, 3).",
                masses, sym),
        _kernel("mass_jacobians", "q, body, out",
                "Translational Jacobians of the mass points, (n_masses, 3, n).", jac, sym),
    ]
    return header + "\n\n".join(kernels)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only compare with the committed file")
    args = ap.parse_args(argv)
    text = generate()
    if args.check:
        same = GENERATED.exists() and GENERATED.read_text() == text
        print("up to date" if same else f"{GENERATED} differs from a fresh regeneration")
        return 0 if same else 1
    GENERATED.write_text(text)
    print(f"wrote {GENERATED}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The symbolic derivation reproduces what the seed report printed (and finds where it was wrong)."""

import sympy as sp

from envs.creature import CREATURE_DH, seed_report_symbolic
from envs.creature.symbolic import derive

S = seed_report_symbolic()
q1, q2, q3, q4, q5, q6, q7, q8 = S.q


def is_zero(expr: sp.Expr) -> bool:
    return sp.simplify(expr) == 0


def test_symbols_are_the_reports():
    assert [s.name for s in S.q] == [f"q{i}" for i in range(1, 9)]
    assert S.D.shape == (8, 8) and S.g.shape == (8, 1)
    free = set().union(*(e.free_symbols for e in S.D)) | set().union(*(e.free_symbols for e in S.g))
    assert {s.name for s in free} <= {"q1", "q2", "q3", "q5", "q6", "q7", "q8", "m1", "m2", "I1", "I2"}


def test_A08_equals_reports_closed_form():
    c, s = sp.cos(q5 + q7), sp.sin(q5 + q7)
    report = sp.Matrix([
        [s, 0, -c, -q2 - q8 * c - q6 * sp.cos(q5)],
        [0, 1, 0, q3],
        [c, 0, s, q1 + q8 * s + q6 * sp.sin(q5) + 10],
        [0, 0, 0, 1],
    ])
    assert all(is_zero(e) for e in S.A08 - report)


def test_gravity_equals_reports_printed_vector():
    m1, m2 = S.m1, S.m2
    arm = q8 * sp.cos(q5 + q7) + q6 * sp.cos(q5)
    printed = sp.Matrix([
        981 * m1 / 100 + 981 * m2 / 100, 0, 0,
        981 * m2 * arm / 100, 981 * m2 * arm / 100,
        981 * m2 * sp.sin(q5) / 100,
        981 * m2 * q8 * sp.cos(q5 + q7) / 100,
        981 * m2 * sp.sin(q5 + q7) / 100,
    ])
    assert all(is_zero(e) for e in S.g - printed)


def test_D_diagonal_claims():
    for i in range(3):
        assert is_zero(S.D[i, i] - (S.m1 + S.m2))
    assert is_zero(S.D[7, 7] - S.m2)
    assert all(is_zero(S.D[i, k] - S.D[k, i]) for i in range(8) for k in range(8))


def test_first_three_coriolis_matrices_do_not_all_vanish():
    """The report claims C1 = C2 = C3 = 0. The tongue's swing pushes the body: C1, C2 are not zero."""
    c1 = S.christoffel[0]
    assert is_zero(c1[4, 4] + S.m2 * (q6 * sp.sin(q5) + q8 * sp.sin(q5 + q7)))
    assert is_zero(c1[6, 6] + S.m2 * q8 * sp.sin(q5 + q7))
    assert is_zero(c1[4, 5] - S.m2 * sp.cos(q5))
    c2 = S.christoffel[1]
    assert is_zero(c2[4, 4] + S.m2 * (q6 * sp.cos(q5) + q8 * sp.cos(q5 + q7)))
    # only the sway (q3) really has none: nothing in the tongue moves along y
    assert all(is_zero(e) for e in S.christoffel[2])


def test_seven_dof_D_is_the_reports_D_without_joint_4():
    sym = derive(CREATURE_DH)
    keep = [0, 1, 2, 4, 5, 6, 7]
    report = S.D.extract(keep, keep)
    a4 = sym.params["a4"]
    ours = sym.D.subs(a4, 10)
    subs = {sp.Symbol(n, real=True): s for n, s in zip(
        ("q1", "q2", "q3", "q5", "q6", "q7", "q8", "m1", "m2", "I1", "I2"),
        (q1, q2, q3, q5, q6, q7, q8, S.m1, S.m2, S.I1, S.I2), strict=True)}
    ours = ours.xreplace(subs)
    assert all(is_zero(e) for e in ours - report)

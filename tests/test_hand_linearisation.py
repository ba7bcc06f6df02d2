"""Exact Jacobians at the paper's operating point against Appendix II.

The operating point of Assumption 2.1 is ``x = 0`` (both links horizontal, at
rest). There the exact A is a double integrator for any torque, because
dM/dq2, dG/dq and dV/d(q, dq) all vanish at x = 0. The printed V11 and V21
keep a spurious term linear in q2, which puts -4.2 and 12 into column q2 of the
hand A; docs/derivation.md explains the numbers.
"""
import numpy as np
import pytest
import sympy as sp

from derive.planar.hand_linearisation import (
    corrected_terms,
    hand_state_space,
    hand_symbols,
    printed_terms,
)

TABLE_3 = {"m1": 1, "m2": 2, "l": sp.Rational(1, 2), "g": sp.Rational(981, 100)}


def _numeric(matrix, s):
    values = {s.m1: TABLE_3["m1"], s.m2: TABLE_3["m2"], s.l: TABLE_3["l"], s.g: TABLE_3["g"]}
    return np.array(matrix.subs(values).evalf(), dtype=float)


@pytest.fixture(scope="module")
def hand():
    s = hand_symbols()
    return s, hand_state_space(s, printed_terms(s)), hand_state_space(s, corrected_terms(s))


@pytest.mark.parametrize("torque", [[0.0, 0.0], [17.1675, 4.905], [-30.0, 12.0]])
def test_exact_B_equals_hand_B(arm2, hand, torque):
    s, (_, B_printed), (_, B_corrected) = hand
    B_exact = arm2.B(np.zeros(4), torque)
    np.testing.assert_allclose(B_exact, _numeric(B_printed, s), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(B_exact, _numeric(B_corrected, s), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(B_exact[2:], [[4.8, -12.0], [-12.0, 36.0]], rtol=1e-12)


@pytest.mark.parametrize("torque", [[0.0, 0.0], [17.1675, 4.905], [-30.0, 12.0]])
def test_exact_A_equals_consistent_expansion_not_printed_one(arm2, hand, torque):
    s, (A_printed, _), (A_corrected, _) = hand
    A_exact = arm2.A(np.zeros(4), torque)
    double_integrator = np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 4))]])
    np.testing.assert_allclose(A_exact, double_integrator, atol=1e-12)
    np.testing.assert_allclose(A_exact, _numeric(A_corrected, s), atol=1e-12)
    difference = _numeric(A_printed, s) - A_exact
    # Only column q2 of the acceleration rows differs: the printed +-1/2 m2 l^2 q2 terms.
    expected = np.zeros((4, 4))
    expected[2, 1], expected[3, 1] = -4.2, 12.0
    np.testing.assert_allclose(difference, expected, atol=1e-12)


def test_printed_spurious_terms_symbolically(hand):
    s = hand[0]
    _, V_printed, G_printed = printed_terms(s)
    _, V_corrected, G_corrected = corrected_terms(s)
    q2 = s.x[1]
    # the terms that survive at first order in the printed V, and nowhere in a correct expansion
    linear_part = V_printed.jacobian(s.x).subs({xi: 0 for xi in s.x})
    assert linear_part[:, 1] == sp.Matrix([s.m2 * s.l**2 / 2, -s.m2 * s.l**2 / 2])
    assert V_corrected == sp.zeros(2, 1)
    # printed G is the gravity load at x = 0 with the sign flipped
    assert sp.simplify(G_printed + G_corrected) == sp.zeros(2, 1)
    assert q2 in V_printed.free_symbols

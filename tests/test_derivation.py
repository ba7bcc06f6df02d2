"""The SymPy derivation against Appendix I, Lagrange's equations and the pendulum."""
import pytest
import sympy as sp

from derive.planar.arm import planar_arm
from derive.planar.lagrange import derive_equations
from derive.planar.paper_model import appendix_i


def test_derived_model_equals_appendix_i_symbolically():
    arm = planar_arm(2)
    eom = derive_equations(arm)
    no_payload = {arm.mp: 0}
    M, V, G = appendix_i(arm)
    assert sp.simplify(eom.M.subs(no_payload) - M) == sp.zeros(2, 2)
    assert sp.simplify(eom.V.subs(no_payload) - V) == sp.zeros(2, 1)
    assert sp.simplify(eom.G.subs(no_payload) - G) == sp.zeros(2, 1)


def test_equations_satisfy_lagrange_for_two_and_three_links():
    for n in (2, 3):
        eom = derive_equations(planar_arm(n))
        assert sp.simplify(eom.lagrange_residual()) == sp.zeros(n, 1), f"n = {n}"


def test_coriolis_matrix_reproduces_coriolis_vector():
    arm = planar_arm(3)
    eom = derive_equations(arm)
    assert sp.expand(eom.C * arm.dq - eom.V) == sp.zeros(3, 1)


def test_one_link_reduces_to_the_rod_pendulum():
    arm = planar_arm(1)
    eom = derive_equations(arm)
    m, l, g, mp = arm.m[0], arm.l[0], arm.g, arm.mp
    q, tau = arm.q[0], arm.tau[0]
    ddq = sp.simplify((tau - eom.V[0] - eom.G[0]) / eom.M[0, 0])
    # uniform rod pivoted at one end: (m l^2 / 3) ddq = tau - m g (l / 2) cos q
    closed_form = (tau - (m / 2 + mp) * g * l * sp.cos(q)) / ((m / 3 + mp) * l**2)
    assert sp.simplify(ddq - closed_form) == 0
    assert sp.simplify(ddq.subs(mp, 0) - (tau - m * g * l / 2 * sp.cos(q)) / (m * l**2 / 3)) == 0


def test_q1_from_a_vertical_rotates_gravity_only():
    """Measuring q1 from the hanging (upright) vertical is the horizontal model at
    q1 - pi/2 (q1 + pi/2): M and V unchanged, G shifted; the one-link hanging rod
    has G = m g (l / 2) sin q, zero and stable at q = 0."""
    base = derive_equations(planar_arm(2))
    q1 = base.arm.q[0]
    for q1_zero, shift in (("hanging", -sp.pi / 2), ("upright", sp.pi / 2)):
        eom = derive_equations(planar_arm(2, q1_zero))
        assert eom.M == base.M and eom.V == base.V, q1_zero
        assert sp.simplify(eom.G - base.G.subs(q1, q1 + shift)) == sp.zeros(2, 1), q1_zero
    rod = derive_equations(planar_arm(1, "hanging"))
    m, l, g, mp, q = rod.arm.m[0], rod.arm.l[0], rod.arm.g, rod.arm.mp, rod.arm.q[0]
    assert sp.simplify(rod.G[0] - (m / 2 + mp) * g * l * sp.sin(q)) == 0


def test_unknown_q1_zero_is_refused():
    with pytest.raises(ValueError, match="q1_zero must be one of"):
        planar_arm(2, "sideways")

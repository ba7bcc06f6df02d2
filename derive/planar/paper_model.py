"""The paper's printed nonlinear model of the 2-link arm (Appendix I), transcribed."""
from __future__ import annotations

import sympy as sp

from derive.planar.arm import PlanarArm

__all__ = ["appendix_i"]


def appendix_i(arm: PlanarArm) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """``M(q)``, ``V(q, dq)``, ``G(q)`` exactly as printed in Appendix I.

    Written in the symbols of ``arm`` (which must have two links); the paper has
    no tip payload, so compare with the derived model at ``mp = 0``.
    """
    if arm.n != 2:
        raise ValueError(f"Appendix I is a 2-link model, got an arm with {arm.n} links")
    m1, m2 = arm.m
    l1, l2 = arm.l
    g = arm.g
    q1, q2 = arm.q
    dq1, dq2 = arm.dq
    third, half = sp.Rational(1, 3), sp.Rational(1, 2)
    M11 = third * m1 * l1**2 + m2 * l1**2 + third * m2 * l2**2 + m2 * l1 * l2 * sp.cos(q2)
    M12 = third * m2 * l2**2 + half * m2 * l1 * l2 * sp.cos(q2)
    M22 = third * m2 * l2**2
    V11 = -m2 * l1 * l2 * sp.sin(q2) * dq1 * dq2 - half * m2 * l1 * l2 * sp.sin(q2) * dq2**2
    V21 = half * m2 * l1 * l2 * sp.sin(q2) * dq1**2
    G11 = (half * m1 * g * l1 * sp.cos(q1) + m2 * g * l1 * sp.cos(q1)
           + half * m2 * g * l2 * sp.cos(q1 + q2))
    G21 = half * m2 * g * l2 * sp.cos(q1 + q2)
    return sp.Matrix([[M11, M12], [M12, M22]]), sp.Matrix([V11, V21]), sp.Matrix([G11, G21])

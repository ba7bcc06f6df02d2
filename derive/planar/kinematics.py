"""Forward kinematics of a planar arm: link angles and the points a drawing joins.

Link ``a`` (0-based) points along its absolute angle from the horizontal,

    theta_a = theta_0 + q_1 + ... + q_(a+1),

with ``theta_0`` the direction of ``q1 = 0`` (0, the horizontal, in Appendix I; -pi/2 or
pi/2 when q1 is measured from the hanging or upright vertical),

so joint ``k`` (the base for k = 0, the tip for k = n) sits at

    P_k = sum_(a<k) l_a (cos theta_a, sin theta_a, 0)       (m, in the x-y plane,
                                                            gravity along -y).
"""
from __future__ import annotations

import sympy as sp

from derive.planar.arm import PlanarArm

__all__ = ["absolute_angles", "joint_points"]


def absolute_angles(arm: PlanarArm) -> list[sp.Expr]:
    """``theta_a = q_1 + ... + q_(a+1)`` plus the angle of ``q1 = 0`` from the horizontal
    (``PlanarArm.q1_offset``, 0 as in Appendix I): angle of link ``a`` from the horizontal (rad)."""
    return [arm.q1_offset + sum(arm.q[: a + 1], sp.S.Zero) for a in range(arm.n)]


def joint_points(arm: PlanarArm) -> sp.Matrix:
    """``P`` (3, n+1): world coordinates (m) of the base joint, each elbow and the tip."""
    theta = absolute_angles(arm)
    columns, x, y = [[0, 0, 0]], sp.S.Zero, sp.S.Zero
    for a in range(arm.n):
        x += arm.l[a] * sp.cos(theta[a])
        y += arm.l[a] * sp.sin(theta[a])
        columns.append([x, y, 0])
    return sp.Matrix(columns).T

"""Forward kinematics of a planar arm: link angles and the points a drawing joins.

Link ``a`` (0-based) points along its absolute angle from the horizontal,

    theta_a = q_1 + ... + q_(a+1),

so joint ``k`` (the base for k = 0, the tip for k = n) sits at

    P_k = sum_(a<k) l_a (cos theta_a, sin theta_a, 0)       (m, in the x-y plane,
                                                            gravity along -y).
"""
from __future__ import annotations

import sympy as sp

from derive.arm import PlanarArm

__all__ = ["absolute_angles", "joint_points"]


def absolute_angles(arm: PlanarArm) -> list[sp.Expr]:
    """``theta_a = q_1 + ... + q_(a+1)``: angle of link ``a`` from the horizontal (rad)."""
    return [sum(arm.q[: a + 1], sp.S.Zero) for a in range(arm.n)]


def joint_points(arm: PlanarArm) -> sp.Matrix:
    """``P`` (3, n+1): world coordinates (m) of the base joint, each elbow and the tip."""
    theta = absolute_angles(arm)
    columns, x, y = [[0, 0, 0]], sp.S.Zero, sp.S.Zero
    for a in range(arm.n):
        x += arm.l[a] * sp.cos(theta[a])
        y += arm.l[a] * sp.sin(theta[a])
        columns.append([x, y, 0])
    return sp.Matrix(columns).T

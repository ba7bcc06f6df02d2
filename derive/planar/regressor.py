"""The planar arm's inverse dynamics as a linear function of the URDF chain's standard parameters.

Body ``i`` (rod ``i`` and, on the last, the payload) has the frame of link ``i`` of the
planar arm's URDF (:mod:`derive.planar.urdf`): origin at joint ``i``, ``x`` along the rod
(angle ``theta_i`` from the horizontal, :func:`~derive.planar.kinematics.absolute_angles`),
``z`` the in-plane normal ``e_perp = (-sin theta_i, cos theta_i)``, ``y`` minus the joint
axis. With ``m``, first moment ``h = (h_x, h_y, h_z)`` and inertia ``J`` about the origin
in that frame (Pinocchio's order, :data:`derive.chain.regressor.BODY_PARAMETERS`), a body
whose origin moves with ``v_i`` and which turns at ``w_i = dtheta_i`` has

    T_i = 1/2 m |v_i|^2 + w_i v_i . (h_x e_perp - h_z e) + 1/2 J_yy w_i^2,
    P_i = g (m y_i + h_x sin theta_i + h_z cos theta_i),

``e = (cos theta_i, sin theta_i)``, ``y_i`` the height of joint ``i`` and
``v_i = sum_(a<i) l_a dtheta_a e_perp(theta_a)``, so ``v_i . e_perp(theta_i)`` and
``v_i . e(theta_i)`` are ``sum_a l_a dtheta_a cos`` and ``sin (theta_i - theta_a)``. The
Lagrangian ``L = sum_k pi_k L_k`` is linear in the parameters, so column ``k`` of ``Y`` is
the Euler-Lagrange operator applied to ``L_k``,

    Y_:k = d/dt dL_k/d(dq) - dL_k/dq,

and the joint columns add ``b_i dq_i + fc_i sign(dq_i) + ia_i ddq_i`` (the planar model has
no friction or armature: their nominal values are 0). Of a body's 10 parameters only
``m, h_x, h_z, J_yy`` move a planar arm; the others' columns are 0 (the base parameters
drop them). ``pi(p)`` of the uniform rods: ``m_i``, ``h = (m_i l_i / 2, 0, 0)``,
``J_yy = J_zz = m_i l_i^2 / 3`` and the URDF's thin-rod ``J_xx = m_i (l_i / 100)^2 / 2``,
the payload ``mp`` a point at ``(l_n, 0, 0)`` of the last body.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.planar.arm import PlanarArm
from derive.planar.kinematics import absolute_angles

__all__ = ["PlanarRegression", "derive_planar_regression"]

#: Index in a body's 10 parameters of ``m, h_x, h_z, J_yy`` (the only ones a planar arm moves).
_M, _HX, _HZ, _JYY = 0, 1, 3, 6


@dataclass(frozen=True)
class PlanarRegression:
    """``tau = Y pi`` of a planar arm.

    Attributes
    ----------
    Y : sympy.Matrix (n, 13 n)
        In ``q, dq, ddq`` and the arm's ``l`` and ``g``.
    nominal : sympy.Matrix (13 n, 1)
        ``pi(p)`` of the uniform rods and the payload (module docstring).
    """

    arm: PlanarArm
    Y: sp.Matrix
    nominal: sp.Matrix


def _relative(arm: PlanarArm, a: int, b: int) -> sp.Expr:
    """``theta_b - theta_a = q_(a+2) + ... + q_(b+1)`` for ``a <= b`` (0-based links)."""
    return sum(arm.q[a + 1: b + 1], sp.S.Zero)


def _body_lagrangians(arm: PlanarArm, i: int) -> dict[int, sp.Expr]:
    """``L_k`` of body ``i`` (0-based) for its parameters ``m, h_x, h_z, J_yy``."""
    theta = absolute_angles(arm)
    dtheta = [sum(arm.dq[: a + 1], sp.S.Zero) for a in range(arm.n)]
    w = dtheta[i]
    speed2 = sum((arm.l[a] * arm.l[b] * dtheta[a] * dtheta[b] * sp.cos(_relative(arm, min(a, b),
                                                                                 max(a, b)))
                  for a in range(i) for b in range(i)), sp.S.Zero)
    along_perp = sum((arm.l[a] * dtheta[a] * sp.cos(_relative(arm, a, i)) for a in range(i)),
                     sp.S.Zero)
    along_e = sum((arm.l[a] * dtheta[a] * sp.sin(_relative(arm, a, i)) for a in range(i)),
                  sp.S.Zero)
    height = sum((arm.l[a] * sp.sin(theta[a]) for a in range(i)), sp.S.Zero)
    return {_M: speed2 / 2 - arm.g * height,
            _HX: w * along_perp - arm.g * sp.sin(theta[i]),
            _HZ: -w * along_e - arm.g * sp.cos(theta[i]),
            _JYY: w ** 2 / 2}


def _euler_lagrange(arm: PlanarArm, L: sp.Expr) -> list[sp.Expr]:
    """``d/dt dL/d(dq_j) - dL/dq_j`` for every joint ``j``."""
    out = []
    for j in range(arm.n):
        p = sp.diff(L, arm.dq[j])
        dt_p = sum((sp.diff(p, arm.q[k]) * arm.dq[k] + sp.diff(p, arm.dq[k]) * arm.ddq[k]
                    for k in range(arm.n)), sp.S.Zero)
        out.append(sp.expand(dt_p - sp.diff(L, arm.q[j])))
    return out


def _nominal(arm: PlanarArm) -> sp.Matrix:
    out = []
    for i in range(arm.n):
        m, l = arm.m[i], arm.l[i]
        body = [m, m * l / 2, 0, 0, m * (l / 100) ** 2 / 2, 0, m * l ** 2 / 3, 0, 0, m * l ** 2 / 3]
        if i == arm.n - 1:
            point = [1, l, 0, 0, 0, 0, l ** 2, 0, 0, l ** 2]
            body = [b + arm.mp * c for b, c in zip(body, point)]
        out += body
    return sp.Matrix(out + [0] * (3 * arm.n))


def derive_planar_regression(arm: PlanarArm) -> PlanarRegression:
    """``Y`` and ``pi(p)`` of ``arm`` (module docstring)."""
    n = arm.n
    # 10 per body, then b, fc and ia per joint: the columns of the chains' regressor
    # (derive.chain.regressor.standard_parameter_names; planar/ does not import chain/)
    Y = sp.zeros(n, 13 * n)
    for i in range(n):
        for k, L in _body_lagrangians(arm, i).items():
            Y[:, 10 * i + k] = sp.Matrix(_euler_lagrange(arm, L))
    for j in range(n):
        Y[j, 10 * n + j] = arm.dq[j]
        Y[j, 11 * n + j] = sp.sign(arm.dq[j])
        Y[j, 12 * n + j] = arm.ddq[j]
    return PlanarRegression(arm=arm, Y=Y, nominal=_nominal(arm))

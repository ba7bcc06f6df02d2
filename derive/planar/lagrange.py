"""Euler-Lagrange equations of a planar arm from its kinetic and potential energy.

The Lagrangian ``L = T(q, dq) - P(q)`` with ``T = 1/2 dq^T M(q) dq`` gives

    M(q) ddq + C(q, dq) dq + G(q) = tau,          (paper eq. 1, V = C dq)

with ``M = d^2 T / d dq^2``, ``G = dP/dq`` and ``C`` built from the Christoffel
symbols of the first kind,

    C_ij = sum_k c_ijk dq_k,   c_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i),

the choice for which ``dM/dt - 2 C`` is skew-symmetric.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.planar.arm import PlanarArm
from derive.planar.kinematics import absolute_angles

__all__ = ["EquationsOfMotion", "kinetic_energy", "kinetic_terms", "potential_energy",
           "derive_equations"]


def _point_speed_squared(arm: PlanarArm, radii: list[sp.Expr]) -> sp.Expr:
    """|v|^2 of a point at ``sum_a radii[a] (cos theta_a, sin theta_a)``.

    ``v = sum_a r_a dtheta_a (-sin theta_a, cos theta_a)``, so
    ``|v|^2 = sum_ab r_a r_b dtheta_a dtheta_b cos(theta_a - theta_b)``, where
    ``theta_a - theta_b = q_{b+1} + ... + q_a``: the identity is applied by
    construction instead of by trigonometric simplification, which keeps the
    derivation fast for more links.
    """
    dtheta = [sum(arm.dq[: a + 1], sp.S.Zero) for a in range(arm.n)]
    total = sp.S.Zero
    for a, ra in enumerate(radii):
        for b, rb in enumerate(radii):
            lo, hi = min(a, b), max(a, b)
            relative = sum(arm.q[lo + 1: hi + 1], sp.S.Zero)
            total += ra * rb * dtheta[a] * dtheta[b] * sp.cos(relative)
    return total


def _link_radii(arm: PlanarArm, i: int) -> list[sp.Expr]:
    """Radii of the centre of mass of link ``i`` (0-based) along links 0..i."""
    return [arm.l[a] if a < i else arm.l[i] / 2 for a in range(i + 1)]


def kinetic_energy(arm: PlanarArm) -> sp.Expr:
    """T = sum_i 1/2 m_i |v_ci|^2 + 1/2 (m_i l_i^2 / 12) dtheta_i^2 + 1/2 mp |v_tip|^2 (J)."""
    T = sp.S.Zero
    for i in range(arm.n):
        dtheta_i = sum(arm.dq[: i + 1], sp.S.Zero)
        T += arm.m[i] / 2 * _point_speed_squared(arm, _link_radii(arm, i))
        T += arm.m[i] * arm.l[i] ** 2 / 24 * dtheta_i**2
    T += arm.mp / 2 * _point_speed_squared(arm, list(arm.l))
    return sp.expand(T)


def potential_energy(arm: PlanarArm) -> sp.Expr:
    """P = g (sum_i m_i y_ci + mp y_tip), heights y measured along +y (J)."""
    theta = absolute_angles(arm)
    P = sp.S.Zero
    for i in range(arm.n):
        y_ci = sum((r * sp.sin(theta[a]) for a, r in enumerate(_link_radii(arm, i))), sp.S.Zero)
        P += arm.m[i] * arm.g * y_ci
    y_tip = sum((arm.l[a] * sp.sin(theta[a]) for a in range(arm.n)), sp.S.Zero)
    return sp.expand(P + arm.mp * arm.g * y_tip)


@dataclass(frozen=True)
class EquationsOfMotion:
    """``M(q) ddq + V(q, dq) + G(q) = tau`` of one arm (paper eq. 1).

    Attributes
    ----------
    M : sympy.Matrix (n, n)
        Inertia matrix (kg m^2).
    C : sympy.Matrix (n, n)
        Coriolis matrix from Christoffel symbols, ``V = C dq`` (kg m^2/s).
    V : sympy.Matrix (n, 1)
        Coriolis/centripetal vector (N m).
    G : sympy.Matrix (n, 1)
        Gravity vector (N m).
    T, P : sympy.Expr
        Kinetic and potential energy (J).
    """

    arm: PlanarArm
    M: sp.Matrix
    C: sp.Matrix
    V: sp.Matrix
    G: sp.Matrix
    T: sp.Expr
    P: sp.Expr

    def lagrange_residual(self) -> sp.Matrix:
        """``d/dt dL/d(dq) - dL/dq - (M ddq + V + G)``, identically zero if correct."""
        arm = self.arm
        L = self.T - self.P
        x = list(arm.q) + list(arm.dq)
        xdot = list(arm.dq) + list(arm.ddq)
        out = []
        for i in range(arm.n):
            p_i = sp.diff(L, arm.dq[i])
            dt_p_i = sum((sp.diff(p_i, xi) * dxi for xi, dxi in zip(x, xdot)), sp.S.Zero)
            out.append(dt_p_i - sp.diff(L, arm.q[i]))
        lhs = sp.Matrix(out)
        return sp.expand(lhs - (self.M * arm.ddq + self.V + self.G))


#: (T, M, C, V) per :func:`_kinetic_key`, derived once per process (:func:`kinetic_terms`).
_KINETIC: dict[tuple, tuple] = {}


def _kinetic_key(arm: PlanarArm) -> tuple:
    """What the kinetic energy of ``arm`` depends on: its symbols, not where ``q1 = 0``
    points (:func:`kinetic_energy` uses only differences of the link angles)."""
    return arm.n, tuple(arm.q), tuple(arm.dq), arm.m, arm.l, arm.mp


def _derive_kinetic_terms(arm: PlanarArm) -> tuple:
    T = kinetic_energy(arm)
    n = arm.n
    M = sp.hessian(T, list(arm.dq)).applyfunc(sp.factor_terms)
    dM = [M.diff(qk) for qk in arm.q]
    C = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = sp.factor_terms(sp.expand(sum(
                (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) / 2 * arm.dq[k] for k in range(n)
            )))
    V = (C * arm.dq).applyfunc(lambda e: sp.factor_terms(sp.expand(e)))
    return T, M.as_immutable(), C.as_immutable(), V.as_immutable()


def kinetic_terms(arm: PlanarArm) -> tuple:
    """``(T, M, C, V)`` of ``arm`` (module docstring): the kinetic energy and what comes
    from it alone. Derived once per process for all arms with the same symbols, so the arms
    that differ only in where ``q1 = 0`` points (``q1_zero``) share the work; the matrices
    returned are fresh mutable copies."""
    key = _kinetic_key(arm)
    if key not in _KINETIC:
        _KINETIC[key] = _derive_kinetic_terms(arm)
    T, M, C, V = _KINETIC[key]
    return T, M.as_mutable(), C.as_mutable(), V.as_mutable()


def derive_equations(arm: PlanarArm) -> EquationsOfMotion:
    """Derive M, C, V, G of ``arm`` from its energies (see module docstring)."""
    T, M, C, V = kinetic_terms(arm)
    P = potential_energy(arm)
    G = sp.Matrix([sp.factor_terms(sp.diff(P, qi)) for qi in arm.q])
    return EquationsOfMotion(arm=arm, M=M, C=C, V=V, G=G, T=T, P=P)

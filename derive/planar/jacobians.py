"""Exact Jacobians of ``f(x, u) = [dq; M(q)^-1 (u - V - G)]``, without inverting M.

With ``h(x, u) = u - V(q, dq) - G(q)`` and ``ddq = M^-1 h``, differentiating
``M ddq = h`` gives, for every state ``x_j``,

    d ddq / d x_j = M^-1 (dh/dx_j - dM/dx_j ddq),      d ddq / d u = M^-1,

so that

    A = [[0, I], [M^-1 (dh/dq - [dM/dq_j ddq]_j), M^-1 dh/d(dq)]],   B = [[0], [M^-1]].

SymPy supplies the exact partials ``dM/dq_j``, ``dh/dq`` and ``dh/d(dq)``; the
solves with M stay linear solves in the generated code, so the expressions grow
with the number of partials (O(n^3)), not with a symbolic inverse.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.planar.lagrange import EquationsOfMotion

__all__ = ["JacobianTerms", "jacobian_terms", "explicit_dynamics", "explicit_jacobians"]


@dataclass(frozen=True)
class JacobianTerms:
    """The exact partial derivatives that A and B are assembled from.

    Attributes
    ----------
    h : sympy.Matrix (n, 1)
        ``u - V - G`` (N m).
    dM_dq : tuple of sympy.Matrix (n, n)
        ``dM/dq_j`` for j = 1..n.
    dh_dq, dh_ddq : sympy.Matrix (n, n)
        ``dh/dq`` and ``dh/d(dq)``.
    """

    h: sp.Matrix
    dM_dq: tuple
    dh_dq: sp.Matrix
    dh_ddq: sp.Matrix


def jacobian_terms(eom: EquationsOfMotion) -> JacobianTerms:
    """Differentiate ``M`` and ``h = u - V - G`` with respect to the state."""
    arm = eom.arm
    h = arm.tau - eom.V - eom.G
    return JacobianTerms(
        h=h,
        dM_dq=tuple(eom.M.diff(qj) for qj in arm.q),
        dh_dq=h.jacobian(arm.q),
        dh_ddq=h.jacobian(arm.dq),
    )


def explicit_dynamics(eom: EquationsOfMotion) -> sp.Matrix:
    """``f(x, u)`` with ``M^-1`` written out symbolically (for tests, small n only)."""
    arm = eom.arm
    ddq = eom.M.LUsolve(arm.tau - eom.V - eom.G)
    return sp.Matrix.vstack(arm.dq, ddq)


def explicit_jacobians(eom: EquationsOfMotion) -> tuple[sp.Matrix, sp.Matrix]:
    """``A = df/dx`` and ``B = df/du`` by direct symbolic differentiation of
    :func:`explicit_dynamics` (the reference the solve formulation is tested against)."""
    arm = eom.arm
    f = explicit_dynamics(eom)
    x = sp.Matrix.vstack(arm.q, arm.dq)
    return f.jacobian(x), f.jacobian(arm.tau)

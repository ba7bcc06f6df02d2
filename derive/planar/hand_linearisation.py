"""The paper's hand linearisation of the 2-link arm (Appendix II, Assumption 2.1).

Assumption 2.1 sets ``sin q ~ q``, ``cos q ~ 1`` and drops ``q^2``, ``dq^2``,
``q dq``. With ``l1 = l2 = l`` the paper prints

    M11 = m1 l^2/3 + 7/3 m2 l^2,  M12 = 5/6 m2 l^2,  M22 = m2 l^2/3,
    V11 = m2 l^2 q2 dq1 dq2 + 1/2 m2 l^2 q2,      V21 = -1/2 m2 l^2 q2,
    G11 = -1/2 m1 g l - 3/2 m2 g l,                G21 = -1/2 m2 g l,

and ``f3, f4 = IM (-V - G + tau)`` with ``IM = M^-1``, ``A = df/dx``, ``B = df/du``.

Applying the same assumption to Appendix I itself gives a different V and G:
every term of V is at least second order (``sin(q2) dq1 dq2 ~ q2 dq1 dq2``,
``sin(q2) dq2^2 ~ q2 dq2^2``, ``sin(q2) dq1^2 ~ q2 dq1^2``), so ``V ~ 0``; the
printed ``1/2 m2 l^2 q2`` terms keep ``q2`` but lose the ``dq^2`` factor, and
carry the opposite sign. ``G ~ +(1/2 m1 + 3/2 m2) g l, +1/2 m2 g l`` (the
printed G has the opposite sign; being constant it does not enter A). The
printed V terms are linear in ``q2`` and so change column ``q2`` of A;
:func:`corrected_terms` is the consistent expansion, whose A equals the exact
Jacobian at ``x = 0``. docs/derivation.md gives both matrices' numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["HandSymbols", "hand_symbols", "printed_terms", "corrected_terms", "hand_state_space"]


@dataclass(frozen=True)
class HandSymbols:
    """Symbols of the hand linearisation: one link length ``l`` for both links."""

    m1: sp.Symbol
    m2: sp.Symbol
    l: sp.Symbol
    g: sp.Symbol
    x: sp.Matrix  # [q1, q2, dq1, dq2]
    tau: sp.Matrix  # [tau1, tau2]


def hand_symbols() -> HandSymbols:
    """Fresh symbols (positive parameters, real states and torques)."""
    m1, m2, l, g = sp.symbols("m1 m2 l g", positive=True)
    x = sp.Matrix(sp.symbols("q1 q2 dq1 dq2", real=True))
    tau = sp.Matrix(sp.symbols("tau1 tau2", real=True))
    return HandSymbols(m1, m2, l, g, x, tau)


def _linear_inertia(s: HandSymbols) -> sp.Matrix:
    third = sp.Rational(1, 3)
    M11 = third * s.m1 * s.l**2 + sp.Rational(7, 3) * s.m2 * s.l**2
    M12 = sp.Rational(5, 6) * s.m2 * s.l**2
    return sp.Matrix([[M11, M12], [M12, third * s.m2 * s.l**2]])


def printed_terms(s: HandSymbols) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """M, V, G of Appendix II exactly as printed."""
    q1, q2, dq1, dq2 = s.x
    half = sp.Rational(1, 2)
    V = sp.Matrix([s.m2 * s.l**2 * q2 * dq1 * dq2 + half * s.m2 * s.l**2 * q2,
                   -half * s.m2 * s.l**2 * q2])
    G = sp.Matrix([-half * s.m1 * s.g * s.l - sp.Rational(3, 2) * s.m2 * s.g * s.l,
                   -half * s.m2 * s.g * s.l])
    return _linear_inertia(s), V, G


def corrected_terms(s: HandSymbols) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """M, V, G of Appendix I under Assumption 2.1, expanded consistently (V ~ 0)."""
    half = sp.Rational(1, 2)
    G = sp.Matrix([half * s.m1 * s.g * s.l + sp.Rational(3, 2) * s.m2 * s.g * s.l,
                   half * s.m2 * s.g * s.l])
    return _linear_inertia(s), sp.zeros(2, 1), G


def hand_state_space(s: HandSymbols, terms) -> tuple[sp.Matrix, sp.Matrix]:
    """A and B of Appendix II at ``x = 0`` from the given ``(M, V, G)`` terms.

    ``f = [dq1, dq2, IM (-V - G + tau)]``, ``A = df/dx|_{x=0}``, ``B = df/dtau``.
    """
    M, V, G = terms
    IM = M.inv()
    acc = IM * (-V - G + s.tau)
    f = sp.Matrix([s.x[2], s.x[3], acc[0], acc[1]])
    at_zero = {xi: 0 for xi in s.x}
    A = f.jacobian(s.x).subs(at_zero).applyfunc(sp.simplify)
    B = f.jacobian(s.tau).subs(at_zero).applyfunc(sp.simplify)
    return A, B

"""The linear design model (paper eqs. 7-8) at an equilibrium operating point.

The operating point is the equilibrium at rest at ``q*``,

    x* = [q*, 0],   u* = G(q*) + friction(0) = G(q*),

so that ``f(x*, u*) = 0`` and ``A = df/dx``, ``B = df/du`` there are a true
linearisation for any arm. The default ``q* = 0`` is Assumption 2.1's point for the
planar arms (links horizontal), where A does not depend on the torque at all
(dM/dq, dG/dq and dV/dx vanish), and the URDF's zero configuration for a URDF arm,
where gravity does enter A (docs/extensions.md). ``C`` selects the joint angles and
``D = 0``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from armctl.base.words import listing
from sim.core.checks import choices_of

__all__ = ["LinearModel", "operating_point_model", "Linearisation", "LINEARISATIONS"]

#: ``"exact"``: Jacobians of the generated model; ``"appendix-ii"``: the paper's
#: printed hand linearisation (2 links only).
Linearisation = Literal["exact", "appendix-ii"]
LINEARISATIONS: tuple[str, ...] = choices_of(Linearisation)


@dataclass(frozen=True)
class LinearModel:
    """``dx/dt = A x + B u``, ``y = C x + D u`` at an operating point (paper eqs. 7-8).

    Attributes
    ----------
    A : ndarray (2n, 2n)
    B : ndarray (2n, n)
    C : ndarray (n, 2n)
        Output matrix selecting the joint angles.
    D : ndarray (n, n)
    source : str
        Where A and B come from, e.g. ``"exact Jacobian at x = 0"``.
    q : ndarray (n,), optional
        The operating point's joint positions ``q*`` (rad or m; None: 0).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    source: str
    q: np.ndarray | None = None

    @property
    def q_op(self) -> np.ndarray:
        """``q*`` (n,), zeros when none was given."""
        return np.zeros(self.n) if self.q is None else np.asarray(self.q, dtype=float)

    @property
    def n(self) -> int:
        return self.B.shape[1]


def operating_point_model(model, source: Linearisation = "exact", q=None) -> LinearModel:
    """(A, B, C, D) of ``model`` at the equilibrium ``x* = [q, 0]``, ``u* = G(q)``
    (``q`` default 0, rad or m) from the chosen ``source``."""
    n = model.n
    if source == "exact":
        q_op = np.zeros(n) if q is None else np.asarray(q, dtype=float).ravel()
        if q_op.shape != (n,) or not np.all(np.isfinite(q_op)):
            raise ValueError(f"operating point q must be {n} finite numbers, got {q!r}")
        x_op, u_op = np.concatenate([q_op, np.zeros(n)]), model.G(q_op)
        A, B = model.A(x_op, u_op), model.B(x_op, u_op)
        where = "x = 0" if not q_op.any() else f"q = {q_op.tolist()}"
        text = f"exact Jacobians of the generated model at {where}, u = G(q)"
    elif source == "appendix-ii":
        if "hand_AB" not in model.functions:
            raise ValueError(f"linearisation 'appendix-ii' exists only for the 2-link arm, "
                             f"not {model.name}")
        A, B = (np.asarray(m) for m in model.functions["hand_AB"](model.p))
        text = "Appendix II as printed (hand linearisation)"
    else:
        raise ValueError(f"linearisation {source!r}; choose from {listing(LINEARISATIONS)}")
    C = np.hstack([np.eye(n), np.zeros((n, n))])
    q_star = None if source != "exact" or q is None else q_op
    return LinearModel(A=A, B=B, C=C, D=np.zeros((n, n)), source=text, q=q_star)

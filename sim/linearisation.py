"""The linear design model (paper eqs. 7-8) at the operating point of Assumption 2.1.

The operating point is ``x = 0`` (links horizontal, at rest). There the exact
Jacobians of the generated model do not depend on the torque (dM/dq, dG/dq,
dV/dx all vanish at ``x = 0``), so ``u = 0`` is used. ``C`` selects the joint
angles and ``D = 0``.
"""
from __future__ import annotations

import numpy as np

from sim.controllers.base import LinearModel

__all__ = ["operating_point_model", "LINEARISATIONS"]

#: ``"exact"``: Jacobians of the generated model; ``"appendix-ii"``: the paper's
#: printed hand linearisation (2 links only).
LINEARISATIONS = ("exact", "appendix-ii")


def operating_point_model(model, source: str = "exact") -> LinearModel:
    """(A, B, C, D) of ``model`` at ``x = 0, u = 0`` from the chosen ``source``."""
    n = model.n
    if source == "exact":
        A = model.A(np.zeros(2 * n), np.zeros(n))
        B = model.B(np.zeros(2 * n), np.zeros(n))
        text = "exact Jacobians of the generated model at x = 0"
    elif source == "appendix-ii":
        if "hand_AB" not in model.functions:
            raise ValueError(f"linearisation 'appendix-ii' exists only for the 2-link arm, "
                             f"not {model.name}")
        A, B = (np.asarray(m) for m in model.functions["hand_AB"](model.p))
        text = "Appendix II as printed (hand linearisation)"
    else:
        raise ValueError(f"linearisation {source!r}; choose from {list(LINEARISATIONS)}")
    C = np.hstack([np.eye(n), np.zeros((n, n))])
    return LinearModel(A=A, B=B, C=C, D=np.zeros((n, n)), source=text)

"""The linear design model (paper eqs. 7-8) at the operating point of Assumption 2.1.

The operating point is ``x = 0`` (links horizontal, at rest). There the exact
Jacobians of the generated model do not depend on the torque (dM/dq, dG/dq,
dV/dx all vanish at ``x = 0``), so ``u = 0`` is used. ``C`` selects the joint
angles and ``D = 0``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from sim.checks import choices_of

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
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    source: str

    @property
    def n(self) -> int:
        return self.B.shape[1]


def operating_point_model(model, source: Linearisation = "exact") -> LinearModel:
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

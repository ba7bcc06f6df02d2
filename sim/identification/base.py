"""Base parameters: the combinations of the standard parameters that the data can see.

The stacked regressor ``W`` (``N n`` x ``P``) at random states has rank ``r < P``: some
parameters never move a joint (the first body's mass), others act only in fixed
combinations. QR with column pivoting, ``W Pi = Q R``, finds ``r`` independent columns:
``r`` is the number of diagonal entries with ``|R_kk| > tol |R_00|``, with the tolerance

    tol = max(N n, P) * eps        (NumPy's ``matrix_rank`` rule, eps = 2.2e-16).

With the independent columns ``W_b`` (in the standard order) and the dependent ones
``W_d = W_b K`` (``K`` by least squares; entries within 1e-10 of a whole number, 0
included, snapped to it),

    tau = W pi = W_b beta,   beta = pi_b + K pi_d = B pi,   B = [1 K] (columns in place),

so ``beta`` are the base parameters and ``B`` (``r`` x ``P``) maps ``pi`` onto them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

__all__ = ["BaseParameters", "base_parameters", "random_states", "RANK_RULE"]

RANK_RULE = "|R_kk| > max(rows, columns) * eps * |R_00| (QR with column pivoting)"
_K_ZERO = 1e-10


@dataclass(frozen=True)
class BaseParameters:
    """``beta = B pi`` (module docstring).

    Attributes
    ----------
    independent : ndarray of int (r,)
        The columns of ``W`` kept, in the standard order.
    B : ndarray (r, P)
        Maps the standard parameters onto the base parameters.
    names : list of str (P,)
        The standard parameters' names.
    tolerance : float
        The relative threshold on ``|R_kk|`` used.
    """

    independent: np.ndarray
    B: np.ndarray
    names: list
    tolerance: float

    @property
    def rank(self) -> int:
        return len(self.independent)

    def of(self, pi) -> np.ndarray:
        """The base parameters of standard parameters ``pi``."""
        return self.B @ np.asarray(pi, dtype=float)

    def combination(self, k: int) -> str:
        """Base parameter ``k`` as a readable sum of standard ones (``Izz_1 + 0.425 m_2``)."""
        terms = []
        for j in np.flatnonzero(self.B[k]):
            c = self.B[k, j]
            if c == 1.0:
                terms.append(("+", self.names[j]))
            elif c == -1.0:
                terms.append(("-", self.names[j]))
            else:
                terms.append(("-" if c < 0 else "+", f"{abs(c):.6g} {self.names[j]}"))
        text = " ".join(f"{sign} {term}" for sign, term in terms)
        return text[2:] if text.startswith("+ ") else "-" + text[2:]

    def combinations(self) -> list[str]:
        return [self.combination(k) for k in range(self.rank)]


def random_states(model, count: int, seed: int):
    """``count`` seeded states: q uniform within the joint limits (within +-pi where the
    model states none), dq within +-(velocity limit or 3), ddq within +-20 (SI units)."""
    rng = np.random.default_rng(seed)
    limits = model.limits
    lower = np.where(np.isfinite(limits.lower), limits.lower, -np.pi)
    upper = np.where(np.isfinite(limits.upper), limits.upper, np.pi)
    vmax = np.where(np.isfinite(limits.velocity), limits.velocity, 3.0)
    q = rng.uniform(lower, upper, (count, model.n))
    dq = rng.uniform(-vmax, vmax, (count, model.n))
    ddq = rng.uniform(-20.0, 20.0, (count, model.n))
    return q, dq, ddq


def base_parameters(regressor, count: int | None = None, seed: int = 21) -> BaseParameters:
    """The base parameters of ``regressor`` (:class:`~sim.identification.regressor.Regressor`)
    from its stack at ``count`` random states (default ``max(100, 2 P / n)``)."""
    count = count or max(100, 2 * regressor.size // regressor.n)
    W = regressor.stacked(*random_states(regressor.model, count, seed))
    return base_parameters_of(W, regressor.names)


def base_parameters_of(W: np.ndarray, names: list) -> BaseParameters:
    """:class:`BaseParameters` of a stacked regressor ``W`` (module docstring)."""
    _, R, pivots = scipy.linalg.qr(W, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    tolerance = max(W.shape) * np.finfo(float).eps
    rank = int(np.sum(diag > tolerance * diag[0])) if diag.size and diag[0] > 0 else 0
    independent = np.sort(pivots[:rank])
    dependent = np.setdiff1d(np.arange(W.shape[1]), independent)
    K = np.linalg.lstsq(W[:, independent], W[:, dependent], rcond=None)[0]
    K[np.abs(K) < _K_ZERO * max(1.0, np.abs(K).max(initial=0.0))] = 0.0
    whole = np.round(K)
    K = np.where(np.abs(K - whole) < _K_ZERO, whole, K)  # 0.9999999999 -> 1
    B = np.zeros((rank, W.shape[1]))
    B[np.arange(rank), independent] = 1.0
    B[:, dependent] = K
    return BaseParameters(independent=independent, B=B, names=list(names), tolerance=tolerance)

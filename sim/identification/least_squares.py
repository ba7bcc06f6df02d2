"""Ordinary and weighted least squares of the base parameters, with standard deviations.

With the stacked base regressor ``W_b`` (``N n`` x ``r``, joint-major) and efforts ``y``:

- **OLS**: ``beta = argmin |W_b beta - y|^2``, residual variance
  ``sigma^2 = |e|^2 / (N n - r)``, covariance ``sigma^2 (W_b^T W_b)^-1``;
- **WLS** (Gautier's): each joint's residual variance from the OLS fit,
  ``sigma_j^2 = |e_j|^2 / (N - r)``, weights every row of joint ``j`` by ``1 / sigma_j``,
  and solves again: covariance ``(W_b^T S^-2 W_b)^-1``.

The standard deviation of ``beta_k`` is the root of the covariance's diagonal, its
relative standard deviation ``100 sd_k / |beta_k|`` percent (large: the data barely see
the parameter). Both are solved by QR (``numpy.linalg.lstsq``), never by the normal
equations.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Fit", "least_squares", "joint_weights"]


@dataclass(frozen=True)
class Fit:
    """One least-squares estimate: ``beta`` (r,), ``sd`` (r,), ``covariance`` (r, r),
    ``sigma`` (n,) the residual standard deviation per joint, ``condition`` the condition
    number of the (weighted) stacked regressor, ``weights`` (n,) per joint (1 for OLS)."""

    method: str
    beta: np.ndarray
    sd: np.ndarray
    covariance: np.ndarray
    sigma: np.ndarray
    condition: float
    weights: np.ndarray

    @property
    def relative_sd(self) -> np.ndarray:
        """``100 sd / |beta|`` (percent; inf where beta is 0)."""
        with np.errstate(divide="ignore"):
            return np.where(self.beta != 0, 100 * self.sd / np.abs(self.beta), np.inf)


def _solve(W, y):
    beta, *_ = np.linalg.lstsq(W, y, rcond=None)
    s = np.linalg.svd(W, compute_uv=False)
    return beta, float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def joint_weights(residual: np.ndarray, n: int, r: int) -> np.ndarray:
    """``sigma_j`` of the module docstring from a joint-major residual."""
    per_joint = residual.reshape(n, -1)
    dof = max(per_joint.shape[1] - r, 1)
    return np.sqrt((per_joint ** 2).sum(axis=1) / dof)


def least_squares(W: np.ndarray, y: np.ndarray, n: int, weighted: bool) -> Fit:
    """OLS, or WLS with weights from an OLS fit's residuals (module docstring)."""
    rows, r = W.shape
    beta, cond = _solve(W, y)
    residual = y - W @ beta
    sigma = joint_weights(residual, n, r)
    if not weighted:
        variance = (residual @ residual) / max(rows - r, 1)
        covariance = variance * np.linalg.inv(W.T @ W)
        return Fit("OLS", beta, np.sqrt(np.diag(covariance)), covariance, sigma, cond,
                   np.ones(n))
    floor = max(sigma.max() * 1e-12, np.finfo(float).tiny)
    weights = 1.0 / np.maximum(sigma, floor)
    scale = np.repeat(weights, rows // n)
    Ww, yw = W * scale[:, None], y * scale
    beta, cond = _solve(Ww, yw)
    sigma = joint_weights(y - W @ beta, n, r)
    covariance = np.linalg.inv(Ww.T @ Ww)
    return Fit("WLS", beta, np.sqrt(np.diag(covariance)), covariance, sigma, cond, weights)

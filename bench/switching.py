"""How close the sliding variables of ISMC and OISMC come to zero at the control instants.

``sign(s_k)`` decides ``+-delta`` of the torque at each sample. Two computations
of the same run can only switch differently at a sample where their values of
``s_k`` straddle zero, so ``min_k |s_k|`` bounds the roundoff-level difference
in ``s`` needed to flip a decision. The sliding variables are recomputed here
from a trajectory with the NumPy laws (vectorised over the samples).
"""
from __future__ import annotations

import numpy as np

from bench.baselines.laws import Law

__all__ = ["sliding_variables", "switching_margin"]


def _reference(r: np.ndarray, t: np.ndarray):
    c, a, w, phi = (r[j::4][None, :] for j in range(4))
    arg = w * t[:, None] + phi
    return c + a * np.sin(arg), (a * w) * np.cos(arg)


def sliding_variables(law: Law, x: np.ndarray, xi: np.ndarray, r, t: np.ndarray):
    """``s_k`` (K, 2) at the samples ``t`` (K,), or None for a law without ``sign(s)``."""
    q_r, dq_r = _reference(np.asarray(r, dtype=float), t)
    q, dq = x[:, :2], x[:, 2:4]
    if law.name == "ismc":
        e, de = q_r - q, dq_r - dq
        return ((de + law.alpha1 * e) + law.alpha2 * xi[:, :2]) - xi[:, 2:4]
    if law.name == "oismc":
        e = np.hstack([q - q_r, dq - dq_r])
        return (e @ law.F.T - xi[:, 2:4]) - xi[:, :2]
    return None


def switching_margin(law: Law, x: np.ndarray, xi: np.ndarray, r, dt: float) -> dict | None:
    """Smallest ``|s_k|`` over the control instants ``k = 1..N-1`` and where it occurs.

    ``s_0`` is reported on its own: OISMC's surface is zero at ``t = 0`` by
    construction (``F e(0) - F e(0)``), so its first decision is ``sign(0) = 0``
    only if both terms are computed identically.

    Returns None for a law without switching; else ``s0`` (per link),
    ``min_abs_s`` and ``at_s`` (size and time of the minimum over ``k >= 1``,
    per link), ``exact_zeros`` (samples ``k >= 1`` with ``s_k = 0``) and
    ``sign_changes`` (per link, a measure of chattering).
    """
    N = len(x) - 1
    t = np.arange(N) * dt
    s = sliding_variables(law, x[:N], xi[:N], r, t)
    if s is None:
        return None
    a = np.abs(s[1:])
    k = a.argmin(axis=0) + 1
    changes = (np.diff(np.sign(s), axis=0) != 0).sum(axis=0)
    return {"s0": s[0].tolist(), "min_abs_s": a.min(axis=0).tolist(), "at_s": (k * dt).tolist(),
            "exact_zeros": int((s[1:] == 0).sum()), "sign_changes": changes.tolist()}

"""How closely a baseline's trajectory reproduces the engine's.

The measure is ``max |q_method - q_engine|`` (rad) over the samples both
cover. With ``sign(s)`` in ISMC and OISMC a roundoff-level difference in ``s``
near ``s = 0`` can flip one switching decision and then differences of order
``dt * delta / M`` (~1e-6 rad) follow; :func:`compare_q` therefore also
reports the longest prefix of the horizon that stays within the tolerance and
the first sample where the held torques differ.
"""
from __future__ import annotations

import numpy as np

__all__ = ["TOLERANCE", "compare_q", "summarise"]

TOLERANCE = 1e-9  # rad


def compare_q(t: np.ndarray, x_engine: np.ndarray, x_other: np.ndarray,
              u_engine: np.ndarray | None = None, u_other: np.ndarray | None = None,
              tol: float = TOLERANCE) -> dict:
    """Agreement of the joint angles of two runs on their common samples.

    Parameters
    ----------
    t : ndarray (M,)
        Sample times of the compared samples (s).
    x_engine, x_other : ndarray (>= M, 4)
        States; only the first ``M`` rows and the angle columns are used.
    u_engine, u_other : ndarray (>= M-1, 2), optional
        Held torques, for the first sample at which they differ.
    tol : float
        Tolerance on ``|dq|`` (rad).

    Returns
    -------
    dict
        ``max_abs_dq`` (rad), ``bitwise`` (all compared angles identical),
        ``horizon_s`` (compared), ``agrees`` (within ``tol`` everywhere),
        ``agree_horizon_s`` (last sample time before the first excess, the whole
        horizon if none), ``first_excess_s`` (None if none) and
        ``first_u_difference_s`` (None if the torques are identical or not given).
    """
    m = t.size
    dq = np.abs(x_other[:m, :2] - x_engine[:m, :2]).max(axis=1)
    over = np.flatnonzero(~(dq <= tol))  # NaN counts as over
    first_u = None
    if u_engine is not None and u_other is not None:
        k = min(m - 1, len(u_engine), len(u_other))
        diff = np.flatnonzero((u_engine[:k] != u_other[:k]).any(axis=1))
        first_u = float(t[diff[0]]) if diff.size else None
    return {
        "max_abs_dq": float(np.nanmax(dq)) if np.isfinite(dq).any() else float("nan"),
        "bitwise": bool(np.array_equal(x_other[:m, :2], x_engine[:m, :2])),
        "horizon_s": float(t[-1]),
        "agrees": bool(over.size == 0),
        "agree_horizon_s": float(t[-1]) if over.size == 0 else float(t[max(over[0] - 1, 0)]),
        "first_excess_s": None if over.size == 0 else float(t[over[0]]),
        "first_u_difference_s": first_u,
    }


def summarise(per_run: dict) -> dict:
    """Worst case over runs: ``{label: compare_q(...)}`` -> one summary dict."""
    values = list(per_run.values())
    worst = max(per_run, key=lambda k: per_run[k]["max_abs_dq"])
    return {
        "max_abs_dq": per_run[worst]["max_abs_dq"],
        "worst_run": worst,
        "bitwise_runs": sum(v["bitwise"] for v in values),
        "runs": len(values),
        "all_agree": all(v["agrees"] for v in values),
        "shortest_agree_horizon_s": min(v["agree_horizon_s"] for v in values),
        "horizon_s": min(v["horizon_s"] for v in values),
    }

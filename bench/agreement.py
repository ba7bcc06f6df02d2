"""How closely two computations of the same run agree: trajectories and measures.

Both sides compute the same IEEE operations in the same order when they agree bit for bit
(the hand-written C against the engine, exact lanes against the scalar engine). Where one
side uses other arithmetic (libmvec's sin/cos in fast lanes), the measures of a chattering
law drift apart by more than the rounding of one step (a flipped ``sign(s)`` decision), so
the report gives the largest relative difference of each measure over the runs.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["MEASURES", "measures_of", "metrics_vector", "compare_measures", "compare_runs"]

#: The per-link measures a batch keeps (the robustness study's summary, by name).
MEASURES = ("mse", "eci", "max_error", "tv_rate", "sign_change_rate", "reversal_rate")


def measures_of(metrics) -> dict:
    """``{name: list per link}`` of a :class:`~sim.core.metrics.RunMetrics` (the names of
    :data:`MEASURES`; ``{"diverged_at": t}`` for a run that diverged)."""
    if not metrics.completed:
        return {"diverged_at": metrics.status.diverged_at}
    out = {"mse": metrics.mse.tolist(), "eci": metrics.eci.tolist(),
           "max_error": metrics.max_error.tolist()}
    out.update({k: v.tolist() for k, v in metrics.chattering.items()})
    return out


def metrics_vector(metrics) -> np.ndarray:
    """Every number of a RunMetrics in a fixed order (NaN where absent), for bitwise checks."""
    diverged = metrics.status.diverged_at
    values = [math.nan if diverged is None else diverged]
    for array in (metrics.mse, metrics.eci, metrics.max_error):
        values += [math.nan] if array is None else list(array)
    for link in sorted(metrics.step):
        values += list(metrics.step[link].as_dict().values())
    for key in sorted(metrics.chattering or {}):
        values += list(metrics.chattering[key])
    return np.array(values, dtype=float)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return math.inf
    both_nan = np.isnan(a) & np.isnan(b)
    scale = np.maximum(np.abs(a), np.abs(b))
    diff = np.where(both_nan, 0.0, np.abs(a - b) / np.where(scale > 0, scale, 1.0))
    return float(np.nan_to_num(diff, nan=math.inf).max()) if diff.size else 0.0


def compare_measures(pairs) -> dict:
    """Over ``(a, b)`` pairs of :func:`measures_of` dicts: how many are equal bit for bit,
    and the largest relative difference of each measure."""
    pairs = list(pairs)
    worst = {name: 0.0 for name in MEASURES}
    equal = diverged_differently = 0
    for a, b in pairs:
        if a == b:
            equal += 1
        if ("diverged_at" in a) != ("diverged_at" in b):
            diverged_differently += 1
            continue
        for name in MEASURES:
            if name in a:
                worst[name] = max(worst[name], _relative(a[name], b[name]))
    return {"runs": len(pairs), "bitwise_equal": equal, "diverged_differently": diverged_differently,
            "max_relative_difference": worst}


def compare_runs(engine, other) -> dict:
    """Trajectory and measures of an engine run against another computation of it.

    ``engine`` is a :class:`~sim.core.trajectory.Trajectory`; ``other`` holds ``x``
    (N+1, 2n), ``u`` (N, n) and ``metrics`` (a RunMetrics).
    """
    m = min(len(engine.x), len(other.x))
    x_equal = bool(np.array_equal(engine.x[:m], other.x[:m])) and len(engine.x) == len(other.x)
    u_equal = bool(np.array_equal(engine.u, other.u))
    metrics_equal = bool(np.array_equal(metrics_vector(engine.metrics),
                                        metrics_vector(other.metrics), equal_nan=True))
    dq = np.abs(engine.x[:m, :] - other.x[:m, :])
    return {"bitwise": x_equal and u_equal and metrics_equal, "x_equal": x_equal,
            "u_equal": u_equal, "metrics_equal": metrics_equal,
            "max_abs_dx": float(np.nanmax(dq)) if dq.size else 0.0}

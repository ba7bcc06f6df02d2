"""The study's measures, accumulated inside the compiled closed loop, one sample at a time.

Every step updates a block ``acc`` of the carried state ``z``
(:func:`~sim.engine.layout.accumulator_layout`), so that a run of any length needs no
trajectory to be measured and costs a few dozen flops per sample. With the samples
``t_k = k dt`` (k = 0..N), the angles ``q_k``, the errors ``e_k = q_r(t_k) - q_k`` and the
applied torques ``u_k`` (k = 0..N-1), per joint:

========================  =============================================================
accumulator               update (definitions of :mod:`sim.core.metrics`)
========================  =============================================================
``e2``                    ``+ e_k^2``; MSE (eq. 33) = e2 / (N + 1)
``u2``                    ``+ u_k^2``; ECI (eq. 34) = u2 dt
``tv``                    ``+ |u_k - u_{k-1}|`` (k >= 1); total variation
``sign_changes``          ``+1`` when ``sign(u_k)`` differs from the last non-zero sign
``sign_last``             the last non-zero ``sign(u_k)``
``reversals``             the same for ``sign(u_k - u_{k-1})`` (last one: ``dsign_last``)
``max_error``             ``max |e_k|`` over ``t_k >= max_error_from``
``before_lo``,            samples before ``max rel`` reached 0.1 / 0.9, where
``before_hi``             ``rel = (q - y0) / (offset - y0)``: the rise time is
                          ``(before_hi - before_lo) dt`` (step links)
``after_out``             ``k + 1`` of the last sample with ``|rel_k - 1| >= 0.02``:
                          the settling time is ``after_out dt``
``rel_max``, ``rel_min``  extremes of ``rel`` (overshoot, undershoot)
``tail_sum``              ``+ (offset - q_k)`` over ``t_k >= tail_start``
``y0``                    ``q_0``, the start of each step
========================  =============================================================

and for the run: ``tail_count``, ``bad`` (1 from the first sample at which a state is not
finite or above the bound) and ``valid`` (samples before it, so the run diverged at
``valid dt``). A link is a step link when its reference is constant and differs from its
start angle (:attr:`sim.core.scenarios.Scenario.step_links`). :func:`finalize` turns the
accumulators into a :class:`~sim.core.metrics.RunMetrics`; the NumPy functions of
:mod:`sim.core.metrics` are the reference the tests hold these against (sums are sequential here,
pairwise in NumPy, so the two agree to rounding).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from sim.core.metrics import RISE_LIMITS, SETTLING_BAND, RunMetrics, StepCharacteristics
from sim.core.trajectory import RunStatus, divergence_reason
from sim.engine.layout import METRIC_SETTINGS, REFERENCE, accumulator_layout

__all__ = ["initial_accumulators", "update_sample", "update_torque", "finalize"]


def _out_of_bounds(x, bound):
    """1 if some entry of ``x`` is not finite or ``|x_i| > bound``, else 0.

    ``fmax`` drops NaN, so the peak misses a NaN entry; the sum of the entries is NaN
    exactly then (or inf), which ``|sum| < inf`` catches. (CasADi folds ``sum * 0`` to 0,
    so that cannot be the test.)"""
    peak, total = ca.fabs(x[0]), x[0]
    for i in range(1, x.numel()):
        peak, total = ca.fmax(peak, ca.fabs(x[i])), total + x[i]
    return ca.logic_or(ca.logic_not(peak <= bound), ca.logic_not(ca.fabs(total) < math.inf))


def update_sample(acc: dict, k, x, q_ref, r, m: dict, dt: float, n: int) -> dict:
    """The accumulators after sample ``k`` (time ``k dt``) with state ``x`` and references
    ``q_ref`` (CasADi columns); ``acc`` and the result map block names to columns.

    Branch-free: conditions enter as 0/1 factors of finite values, and "first time" and
    "last time" become counts (``rel_max`` only grows, so the first sample with
    ``rel >= 0.1`` is the number of samples before ``rel_max`` reached it).
    """
    t = k * dt
    q = x[:n]
    e = q_ref - q
    offset = REFERENCE.column(r, "offset", n)
    rel = (q - acc["y0"]) / (offset - acc["y0"])
    rel_max = ca.fmax(acc["rel_max"], rel)
    lo, hi = RISE_LIMITS
    in_tail = t >= m["tail_start"]
    bad = ca.fmax(acc["bad"], _out_of_bounds(x, m["bound"]))
    return {
        **acc,
        "e2": acc["e2"] + e * e,
        "max_error": ca.fmax(acc["max_error"], (t >= m["max_error_from"]) * ca.fabs(e)),
        "before_lo": acc["before_lo"] + (rel_max < lo),
        "before_hi": acc["before_hi"] + (rel_max < hi),
        "after_out": ca.fmax(acc["after_out"], (ca.fabs(rel - 1) >= SETTLING_BAND) * (k + 1)),
        "rel_max": rel_max,
        "rel_min": ca.fmin(acc["rel_min"], rel),
        "tail_sum": acc["tail_sum"] + in_tail * (offset - q),
        "tail_count": acc["tail_count"] + in_tail,
        "bad": bad,
        "valid": acc["valid"] + (1 - bad),
    }


def _count_change(count, last, s):
    """``(count', last')``: one more when the sign ``s`` (-1, 0 or 1) is non-zero and opposite
    to the last non-zero sign; zeros are skipped, as in :func:`sim.core.metrics.chattering`."""
    return count + (s * last < 0), s + (s == 0) * last


def update_torque(acc: dict, k, u, u_last) -> dict:
    """The accumulators after the torque ``u`` held over step ``k`` (``u_last`` the one before)."""
    later = k >= 1
    du = u - u_last
    sign_changes, sign_last = _count_change(acc["sign_changes"], acc["sign_last"], ca.sign(u))
    reversals, dsign_last = _count_change(acc["reversals"], acc["dsign_last"],
                                          later * ca.sign(du))
    return {**acc, "u2": acc["u2"] + u * u, "tv": acc["tv"] + later * ca.fabs(du),
            "sign_changes": sign_changes, "sign_last": sign_last,
            "reversals": reversals, "dsign_last": dsign_last}


def initial_accumulators(x0, q_ref0, r, m: dict, dt: float, n: int) -> dict:
    """The accumulators after sample 0 (the initial state ``x0``)."""
    zeros = ca.DM.zeros(n)
    acc = {name: zeros for name in ("e2", "u2", "tv", "sign_changes", "sign_last", "reversals",
                                    "dsign_last", "max_error", "before_lo", "before_hi",
                                    "after_out", "tail_sum")}
    acc.update(rel_max=-math.inf * ca.DM.ones(n), rel_min=math.inf * ca.DM.ones(n),
               y0=x0[:n], tail_count=ca.DM(0), bad=ca.DM(0), valid=ca.DM(0))
    return update_sample(acc, 0, x0, q_ref0, r, m, dt, n)


def _maybe(value: float) -> float:
    return math.nan if value < 0 else float(value)


def finalize(acc_vector: np.ndarray, n: int, steps: int, dt: float, r: np.ndarray,
             bound: float) -> RunMetrics:
    """The :class:`~sim.core.metrics.RunMetrics` of a run from its final accumulators.

    ``steps`` is the number of steps run (N); ``r`` the run's references, whose step links
    (amplitude 0) get step characteristics.
    """
    acc = accumulator_layout(n).split(np.asarray(acc_vector, dtype=float))
    if acc["bad"][0]:
        return RunMetrics(RunStatus(float(acc["valid"][0]) * dt, divergence_reason(bound)))
    span = steps * dt
    step = {}
    # step links: constant references away from the start (as Scenario.step_links)
    for i in np.flatnonzero((REFERENCE.values(r, "amplitude") == 0)
                            & (REFERENCE.values(r, "offset") != acc["y0"])):
        reached_hi = acc["before_hi"][i] <= steps
        after_out = acc["after_out"][i]
        settling = math.nan if after_out == steps + 1 else float(after_out) * dt
        step[f"link{i + 1}"] = StepCharacteristics(
            rise_time=float(acc["before_hi"][i] * dt - acc["before_lo"][i] * dt) if reached_hi
            else math.nan,
            settling_time=settling,
            overshoot=max(0.0, float(acc["rel_max"][i]) - 1.0) * 100.0,
            undershoot=max(0.0, -float(acc["rel_min"][i])) * 100.0,
            steady_state_error=abs(float(acc["tail_sum"][i]) / float(acc["tail_count"][0])))
    return RunMetrics(
        RunStatus(), mse=acc["e2"] / (steps + 1), eci=acc["u2"] * dt, step=step,
        chattering={"tv_rate": acc["tv"] / span, "sign_change_rate": acc["sign_changes"] / span,
                    "reversal_rate": acc["reversals"] / span},
        max_error=acc["max_error"].copy())


def metric_settings(duration: float, dt: float, steps: int, bound: float, tail: float,
                    max_error_from: float | None) -> np.ndarray:
    """The runtime vector ``m`` (:data:`~sim.engine.layout.METRIC_SETTINGS`)."""
    m = np.zeros(METRIC_SETTINGS.size)
    m[METRIC_SETTINGS.slice("tail_start")] = steps * dt - tail
    m[METRIC_SETTINGS.slice("max_error_from")] = (duration / 2 if max_error_from is None
                                                  else max_error_from)
    m[METRIC_SETTINGS.slice("bound")] = bound
    return m

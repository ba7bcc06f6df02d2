"""Performance measures of Section 4: step characteristics, MSE (eq. 33), ECI (eq. 34).

Step characteristics of a link whose reference steps from its initial angle
``y0`` to ``target`` at ``t = 0`` (definitions of ``control.step_info`` with
``final_output = target``, applied to ``y - y0``; :func:`step_characteristics`
equals ``control.step_info`` wherever both are defined, which the tests check):

- rise time: first time ``y`` reaches 90 % of the step minus first time it
  reaches 10 % (s); NaN if 90 % is never reached;
- settling time: first sample after which ``|y - target| < 2 % |step|`` for
  good (s); NaN if still outside at the end;
- overshoot: ``max(0, max(y) - target) / |step|`` in %;
- undershoot: ``max(0, -min(y - y0)) / |step|`` in % (motion against the step);
- steady-state error: ``|mean(target - y)|`` over the last ``tail`` s (rad),
  a mean because sliding-mode chattering makes a single final sample noisy.

MSE (eq. 33) is ``sum_j e_j^2 / (N + 1)`` over all samples ``t_0..t_N`` of the error
``e = q_r - q``. ECI (eq. 34) is read as ``int_0^T u^2 dt``, exact for the
held torque: ``sum_k u_k^2 dt`` (N^2 m^2 s).

Chattering of a held torque sequence ``u_0..u_{N-1}`` over ``T = N dt``:

- total variation rate ``sum_k |u_{k+1} - u_k| / T`` (N m/s);
- sign-change rate: changes of sign of ``u`` per second (zeros skipped);
- reversal rate: changes of sign of ``u_{k+1} - u_k`` per second, i.e. how often
  the torque turns back (chattering shows as one reversal per sample).

These functions are the definitions. The engine computes the same measures while it runs,
inside the compiled loop (:mod:`sim.engine.online_metrics`), and that is what the study,
the sweeps and the tuner read (a run needs no trajectory to be measured);
``tests/test_online_metrics.py`` holds the two equal on every controller and case.
:func:`measure` measures a kept trajectory; a run that diverged (its
:class:`~sim.core.trajectory.RunStatus`) gets no measures at all.
:func:`measure_horizons` gives the same measures for several prefixes of one run (the
horizons of the reading search), equal to :func:`measure` of each prefix.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from sim.core.checks import whole_multiple

__all__ = ["StepCharacteristics", "step_characteristics", "step_characteristics_at", "mse", "eci",
           "STEP_TAIL_S", "RISE_LIMITS", "SETTLING_BAND", "chattering", "max_error_after",
           "RunMetrics", "measure", "measure_horizons"]

STEP_TAIL_S = 0.5  # s over which the steady-state error is averaged
RISE_LIMITS = (0.1, 0.9)  # fractions of the step between which the rise time is taken
SETTLING_BAND = 0.02  # fraction of the step inside which the response has settled


@dataclass(frozen=True)
class StepCharacteristics:
    """Step-response measures (s, s, %, %, rad); NaN where undefined."""

    rise_time: float
    settling_time: float
    overshoot: float
    undershoot: float
    steady_state_error: float

    def as_dict(self) -> dict:
        """Plain floats, NaN as None (for JSON)."""
        return {k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in asdict(self).items()}


def _first_index(mask: np.ndarray) -> int | None:
    first = int(np.argmax(mask))
    return first if mask[first] else None


def step_characteristics(t, y, target: float, y0: float = 0.0, *,
                         threshold: float = SETTLING_BAND,
                         rise_limits: tuple[float, float] = RISE_LIMITS,
                         tail: float = STEP_TAIL_S) -> StepCharacteristics:
    """Measures of the step response ``y(t)`` from ``y0`` to ``target`` (see module docstring).

    Parameters
    ----------
    t : array_like (N+1,)
        Sample times (s), increasing.
    y : array_like (N+1,)
        Response (rad).
    target, y0 : float
        Reference after and initial value before the step (rad); ``target != y0``.
    """
    t = np.asarray(t, dtype=float)
    return step_characteristics_at(t, y, target, y0, [t.size - 1], threshold=threshold,
                                   rise_limits=rise_limits, tail=tail)[0]


def step_characteristics_at(t, y, target: float, y0: float, ends, *, threshold: float = 0.02,
                            rise_limits: tuple[float, float] = (0.1, 0.9),
                            tail: float = STEP_TAIL_S) -> list[StepCharacteristics]:
    """:func:`step_characteristics` of every prefix ``y[:end + 1]``, ``end`` in ``ends``
    (sample indices), from one pass over ``y``: first crossings, the last sample outside
    the band and the running extremes are shared by all prefixes. Each result equals
    :func:`step_characteristics` of that prefix exactly.
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    height = target - y0
    if height == 0:
        raise ValueError("step height target - y0 must be non-zero")
    rel = (y - y0) / height  # 0 at the start, 1 at the target
    lo, hi = (_first_index(rel >= limit) for limit in rise_limits)
    outside = np.abs(rel - 1.0) >= threshold
    last_outside = np.maximum.accumulate(np.where(outside, np.arange(t.size), -1))
    peak, trough = np.maximum.accumulate(rel), np.minimum.accumulate(rel)
    out = []
    for end in ends:
        rise = float(t[hi] - t[lo]) if hi is not None and hi <= end else math.nan
        last = int(last_outside[end])
        settling = float(t[0]) if last < 0 else float(t[last + 1]) if last < end else math.nan
        start = int(np.searchsorted(t[: end + 1], t[end] - tail, side="left"))
        sse = abs(float(np.mean(target - y[start: end + 1])))
        out.append(StepCharacteristics(rise, settling, max(0.0, float(peak[end]) - 1.0) * 100.0,
                                       max(0.0, -float(trough[end])) * 100.0, sse))
    return out


def mse(e) -> np.ndarray:
    """Eq. (33) per column of ``e`` (N+1, n): ``sum_j e_j^2 / N_samples`` (rad^2)."""
    e = np.asarray(e, dtype=float)
    return np.mean(e**2, axis=0)


def eci(u, dt: float) -> np.ndarray:
    """Eq. (34) as ``int u^2 dt = sum_k u_k^2 dt`` per column of held ``u`` (N, n)."""
    return np.sum(np.asarray(u, dtype=float) ** 2, axis=0) * dt


def _sign_changes(v: np.ndarray) -> np.ndarray:
    out = np.empty(v.shape[1])
    for j in range(v.shape[1]):
        signs = np.sign(v[:, j])
        if not signs.all():
            signs = signs[signs != 0]
        out[j] = np.count_nonzero(signs[1:] != signs[:-1])
    return out


def chattering(u, dt: float) -> dict[str, np.ndarray]:
    """Total variation, sign-change and reversal rates of held ``u`` (N, n), per column.

    Returns ``{"tv_rate": N m/s, "sign_change_rate": 1/s, "reversal_rate": 1/s}``
    (definitions in the module docstring); ``du`` is computed once for all three.
    """
    u = np.asarray(u, dtype=float)
    span = u.shape[0] * dt
    du = np.diff(u, axis=0)
    return {"tv_rate": np.abs(du).sum(axis=0) / span,
            "sign_change_rate": _sign_changes(u) / span,
            "reversal_rate": _sign_changes(du) / span}


def max_error_after(t, e, t_from: float) -> np.ndarray:
    """``max |e|`` over the samples with ``t >= t_from``, per column (rad)."""
    t, e = np.asarray(t), np.asarray(e, dtype=float)
    start = int(np.searchsorted(t, t_from))
    return np.abs(e[start:]).max(axis=0)


@dataclass(frozen=True)
class RunMetrics:
    """The measures of one run; all None (and ``step`` empty) when it diverged.

    Attributes
    ----------
    status : sim.core.trajectory.RunStatus
    mse, eci : ndarray (n,) or None
        Per link: rad^2 (eq. 33), N^2 m^2 s (eq. 34).
    step : dict of str to StepCharacteristics
        ``"link<i>"`` for every link whose reference is a step.
    chattering : dict of str to ndarray (n,), or None
        :func:`chattering` of the held torque, when asked for.
    max_error : ndarray (n,) or None
        ``max |e|`` from ``max_error_from`` s on, when asked for.
    """

    status: object
    mse: np.ndarray | None = None
    eci: np.ndarray | None = None
    step: dict = field(default_factory=dict)
    chattering: dict | None = None
    max_error: np.ndarray | None = None

    @property
    def completed(self) -> bool:
        return self.status.completed

    def record(self) -> dict:
        """``mse``, ``eci`` (per link lists), ``eci_total`` (their sum, in link order) and
        ``step`` (``{"link1": StepCharacteristics.as_dict(), ...}``) as results.json holds
        them; all None for a run that diverged."""
        if not self.completed:
            return {"mse": None, "eci": None, "eci_total": None, "step": None}
        eci = self.eci.tolist()
        return {"mse": self.mse.tolist(), "eci": eci, "eci_total": float(sum(eci)),
                "step": {link: values.as_dict() for link, values in self.step.items()}}


def measure(traj, scenario, *, q_ref=None, step: bool = True, with_chattering: bool = False,
            max_error_from: float | None = None) -> RunMetrics:
    """The measures of ``traj``, a run of ``scenario`` (see the module docstring).

    Parameters
    ----------
    traj : sim.core.trajectory.Trajectory
    scenario : sim.core.scenarios.Scenario
        Gives the references and which links step from where.
    q_ref : ndarray (N+1, n), optional
        ``scenario.reference_angles(traj.t)``, if the caller has it already.
    step : bool
        Step characteristics of the links with a step reference.
    with_chattering : bool
        Total variation, sign-change and reversal rates of ``u``.
    max_error_from : float, optional
        Time (s) from which :func:`max_error_after` is taken.
    """
    if not traj.status.completed:
        return RunMetrics(traj.status)
    if q_ref is None:
        q_ref = scenario.reference_angles(traj.t)
    (core,) = _measure_prefixes(traj, scenario, [traj.t.size - 1], q_ref, step)
    if not (with_chattering or max_error_from is not None):
        return core
    e = q_ref - traj.q
    return RunMetrics(
        core.status, mse=core.mse, eci=core.eci, step=core.step,
        chattering=chattering(traj.u, traj.dt) if with_chattering else None,
        max_error=None if max_error_from is None else max_error_after(traj.t, e, max_error_from))


def measure_horizons(traj, scenario, horizons, *, q_ref=None, step: bool = True) -> list[RunMetrics]:
    """:func:`measure` of the run cut at each of ``horizons`` (s): the prefix of samples
    ``t <= T``, exactly as if the run had been simulated for ``T`` only (so one run of
    the longest horizon serves every shorter one). A prefix that ends before the run
    diverged is complete. Step times, running extremes and the band test are computed once
    for all prefixes (:func:`step_characteristics_at`).

    Parameters
    ----------
    horizons : sequence of float
        Whole multiples of ``traj.dt``, each in ``(0, t_N]`` (s).
    """
    t = np.asarray(traj.t)
    # a run that diverged ends at its divergence: every later horizon shares its status
    last = t.size if traj.status.completed else math.inf
    ends = []
    for horizon in horizons:
        end = whole_multiple(horizon, traj.dt)
        if end is None or end >= last:
            raise ValueError(f"horizon {horizon!r} s must be a whole multiple of dt = {traj.dt:g} s "
                             f"in (0, {t[-1]:g}]")
        ends.append(end)
    if q_ref is None:
        q_ref = scenario.reference_angles(t)
    return _measure_prefixes(traj, scenario, ends, q_ref, step)


def _prefix_status(status, t_end: float):
    """The status of the run's prefix up to ``t_end``: complete if it ends before the
    divergence (every earlier sample is within the bound)."""
    if status.completed or status.diverged_at > t_end:
        return replace(status, diverged_at=None, reason="")
    return status


def _measure_prefixes(traj, scenario, ends, q_ref, step: bool) -> list[RunMetrics]:
    """MSE, ECI and step characteristics of the prefixes ending at sample ``ends``."""
    statuses = [_prefix_status(traj.status, end * traj.dt) for end in ends]
    done = [end for end, st in zip(ends, statuses) if st.completed]
    # running sums of e^2 and u^2: numpy sums along axis 0 row by row, so each prefix sum
    # is bit for bit the sum mse() and eci() form over that prefix (tested)
    e2_sum = np.cumsum((q_ref - traj.q) ** 2, axis=0)
    u2_sum = np.cumsum(traj.u ** 2, axis=0)
    steps = {}
    if step and done:
        for i in scenario.step_links:
            steps[f"link{i + 1}"] = step_characteristics_at(
                traj.t, traj.q[:, i], scenario.references[i].offset, scenario.q0[i], done)
    out, k = [], 0
    for end, status in zip(ends, statuses):
        if not status.completed:
            out.append(RunMetrics(status))
            continue
        # eqs. (33)-(34) of the prefix: mse(e[:end + 1]) and eci(u[:end], dt)
        out.append(RunMetrics(status, mse=e2_sum[end] / (end + 1), eci=u2_sum[end - 1] * traj.dt,
                              step={link: values[k] for link, values in steps.items()}))
        k += 1
    return out

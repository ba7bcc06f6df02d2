"""Joint references given as samples: via points (minimum-jerk or a quintic spline) and
recorded trajectories (a cubic spline through the samples).

Every kind answers the same small protocol, :class:`JointReference`:
``sample(t) -> (q_r, dq_r, ddq_r)`` at the times ``t`` (s), each of shape ``t.shape``
(rad, rad/s, rad/s^2; m, m/s, m/s^2 for a prismatic joint), ``evaluate(t) -> q_r`` and
``is_step`` (True only for a constant reference). The sine/step
:class:`~sim.core.scenarios.LinkReference` answers it too.

Via points ``(t_k, p_k)``, ``k = 0..K-1``, ``0 <= t_0 < t_1 < ...``:

- ``"minimum-jerk"``: at rest at every via point; between two of them the rest-to-rest
  quintic ``q = p_k + (p_{k+1} - p_k)(10 s^3 - 15 s^4 + 6 s^5)``,
  ``s = (t - t_k) / (t_{k+1} - t_k)`` (Flash and Hogan's minimum-jerk profile), so
  ``dq = (p_{k+1} - p_k)(30 s^2 - 60 s^3 + 30 s^4) / T_k`` and
  ``ddq = (p_{k+1} - p_k)(60 s - 180 s^2 + 120 s^3) / T_k^2``;
- ``"quintic"``: one C^4 quintic spline through every point
  (:func:`scipy.interpolate.make_interp_spline`, ``k = 5``) with ``dq = ddq = 0`` at the
  first and the last point; it passes through the inner points without stopping.

Before ``t_0`` the reference holds ``p_0``, after ``t_{K-1}`` it holds ``p_{K-1}`` (zero
rates).

A recording ``(t_i, q_i)`` is interpolated by the C^2 cubic spline
(:class:`scipy.interpolate.CubicSpline`, "not-a-knot" ends) and differentiated from it. It
is defined on ``[t_0, t_end]`` only: sampling outside raises ValueError naming the range (a
scenario file is checked against its duration up front, :mod:`sim.core.scenario_file`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

import numpy as np

__all__ = ["JointReference", "ViaPoints", "Recorded", "SHAPES", "MIN_RECORDED", "TIME_SLACK"]

Shape = Literal["minimum-jerk", "quintic"]
#: The allowed ``ViaPoints.shape`` values.
SHAPES = ("minimum-jerk", "quintic")
#: The fewest samples a recording may hold (a not-a-knot cubic needs four).
MIN_RECORDED = 4
#: How far past its ends (s, relative to ``1 + |t|``) a recording may be sampled: the rounding
#: of ``k dt`` at the last step, never a real extrapolation.
TIME_SLACK = 1e-9


@runtime_checkable
class JointReference(Protocol):
    """What the engine and the studies ask of one joint's reference."""

    is_step: bool

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_r, dq_r, ddq_r)`` at the times ``t`` (s), each of shape ``t.shape``."""

    def evaluate(self, t) -> np.ndarray:
        """``q_r`` at the times ``t`` (s), shape ``t.shape``."""


def _floats(owner: str, name: str, values) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} = {values!r} must be a sequence of numbers") from None
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"{owner}.{name} = {values!r} must be finite")
    return out


def _check_times(owner: str, name: str, times: np.ndarray, least: int) -> None:
    if len(times) < least:
        raise ValueError(f"{owner}.{name} holds {len(times)} times; give at least {least}")
    steps = np.diff(times)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise ValueError(f"{owner}.{name} must be strictly increasing: {name}[{k + 1}] = "
                         f"{float(times[k + 1])!r} s follows {float(times[k])!r} s")


@dataclass(frozen=True)
class ViaPoints:
    """Via points ``positions[k]`` (rad, or m) at ``times[k]`` (s), joined with ``shape``
    (module docstring)."""

    times: tuple[float, ...]
    positions: tuple[float, ...]
    shape: Shape = "minimum-jerk"
    _spline: object = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self):
        times = _floats("ViaPoints", "times", self.times)
        positions = _floats("ViaPoints", "positions", self.positions)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "positions", positions)
        if self.shape not in SHAPES:
            raise ValueError(f"ViaPoints.shape = {self.shape!r}; choose from {list(SHAPES)}")
        if len(times) != len(positions):
            raise ValueError(f"ViaPoints: {len(times)} times but {len(positions)} positions; "
                             "give one position per time")
        _check_times("ViaPoints", "times", np.array(times), 2)
        if times[0] < 0:
            raise ValueError(f"ViaPoints.times[0] = {times[0]!r} s must be >= 0")
        if self.shape == "quintic":
            from scipy.interpolate import make_interp_spline  # only when needed

            ends = [(1, 0.0), (2, 0.0)]
            spline = make_interp_spline(times, positions, k=5, bc_type=(ends, ends))
            object.__setattr__(self, "_spline", spline)

    @property
    def is_step(self) -> bool:
        return False

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_r, dq_r, ddq_r)`` at the times ``t`` (s), each of shape ``t.shape``."""
        t = np.asarray(t, dtype=float)
        times, positions = np.array(self.times), np.array(self.positions)
        inside = (t > times[0]) & (t < times[-1])
        q = np.where(t <= times[0], positions[0], positions[-1]).astype(float)
        dq, ddq = np.zeros(t.shape), np.zeros(t.shape)
        ti = t[inside]
        if self.shape == "quintic":
            q[inside], dq[inside], ddq[inside] = (self._spline(ti, nu) for nu in range(3))
            return q, dq, ddq
        k = np.clip(np.searchsorted(times, ti, side="right") - 1, 0, len(times) - 2)
        span, rise = times[k + 1] - times[k], positions[k + 1] - positions[k]
        s = (ti - times[k]) / span
        q[inside] = positions[k] + rise * s**3 * (10 - 15 * s + 6 * s**2)
        dq[inside] = rise / span * 30 * s**2 * (1 - s) ** 2
        ddq[inside] = rise / span**2 * 60 * s * (1 - 3 * s + 2 * s**2)
        return q, dq, ddq

    def evaluate(self, t) -> np.ndarray:
        """``q_r`` at the times ``t`` (s)."""
        return self.sample(t)[0]


@dataclass(frozen=True, eq=False)
class Recorded:
    """A recorded joint trajectory ``q`` (rad, or m) at the times ``t`` (s), interpolated by a
    not-a-knot cubic spline (module docstring); equal only to itself."""

    t: np.ndarray
    q: np.ndarray
    _spline: object = field(init=False, repr=False, default=None)

    def __post_init__(self):
        t = np.array(self.t, dtype=float).ravel()
        q = np.array(self.q, dtype=float).ravel()
        if t.shape != q.shape:
            raise ValueError(f"Recorded: {t.size} times but {q.size} positions; give one "
                             "position per time")
        for name, values in (("t", t), ("q", q)):
            if not np.all(np.isfinite(values)):
                i = int(np.argmax(~np.isfinite(values)))
                raise ValueError(f"Recorded.{name}[{i}] = {float(values[i])!r} must be finite")
        _check_times("Recorded", "t", t, MIN_RECORDED)
        t.setflags(write=False)
        q.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "q", q)
        from scipy.interpolate import CubicSpline  # only when needed

        object.__setattr__(self, "_spline", CubicSpline(t, q, bc_type="not-a-knot"))

    @property
    def is_step(self) -> bool:
        return False

    @property
    def span(self) -> tuple[float, float]:
        """``(t_0, t_end)`` (s), where the recording is defined."""
        return float(self.t[0]), float(self.t[-1])

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_r, dq_r, ddq_r)`` at the times ``t`` (s), each of shape ``t.shape``.

        Raises
        ------
        ValueError
            A time lies outside ``[t_0, t_end]`` (beyond the rounding slack
            :data:`TIME_SLACK`).
        """
        t = np.asarray(t, dtype=float)
        t0, t1 = self.span
        if t.size:
            lo, hi = float(np.min(t)), float(np.max(t))
            if (not (lo >= t0 - TIME_SLACK * (1 + abs(t0)))
                    or not (hi <= t1 + TIME_SLACK * (1 + abs(t1)))):
                bad = lo if not lo >= t0 - TIME_SLACK * (1 + abs(t0)) else hi
                raise ValueError(f"the recording is defined on t = {t0:g} ... {t1:g} s only, "
                                 f"asked at t = {bad!r} s")
        tc = np.clip(t, t0, t1)
        return self._spline(tc), self._spline(tc, 1), self._spline(tc, 2)

    def evaluate(self, t) -> np.ndarray:
        """``q_r`` at the times ``t`` (s)."""
        return self.sample(t)[0]

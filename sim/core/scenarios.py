"""The cases a study runs: joint references and initial states (the paper's Section 4, or
their analogues fitted to an arm's limits).

A link reference is ``q_r(t) = offset + amplitude sin(omega t + phase)`` (rad),
so that a step of height ``h`` applied at ``t = 0`` is ``offset = h``,
``amplitude = 0``; its derivatives are analytic. A case may also hold references given as
samples (:mod:`sim.core.references`: via points, recordings), read from a scenario file
(:mod:`sim.core.scenario_file`); every kind answers ``sample(t) -> (q_r, dq_r, ddq_r)``.
For the arm of ``n`` links:

- Case I: every link steps to 0.7854 rad.
- Case II: link 1 steps, links 2..n follow 0.7854 sin(t).
- Case III: link n steps, links 1..n-1 follow 0.7854 sin(t).

Links with the dynamic (sine) input start at ``sine_start`` rad (pi/2, the
paper's "starting position for the dynamic input"), the others at 0; all at rest.

On an arm other than the paper's (:func:`cases_for`) the same three cases are fitted to
its limits (:func:`arm_cases`): every joint starts at rest at the design pose ``q*``, the
centre of its range (0 where it has no limits), a gravity-loaded pose; a step is
``h = min(0.7854, RANGE_FRACTION x range, e v_max / BANDWIDTH)`` up from ``q*``; a sine is
``q* + A sin(t)`` with ``A = min(h, velocity limit / 2 / (1 rad/s))``, starting on its
reference. Every reference then stays inside the joint's position limits and its rate
below half the velocity limit (prismatic joints alike, in m and m/s), and a step is one the
per-arm designs can follow within the velocity limit: critically damped at ``BANDWIDTH``
(``w``, 10 rad/s), the response to a step ``h`` peaks at the rate ``h w / e`` (at ``t = 1 /
w``), so ``h <= e v_max / w`` keeps it at or below ``v_max`` (Kinova Gen2's 0.63 rad/s joints
step by 0.171 rad instead of 0.785, which their designs would have crossed at 2.9 rad/s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.core.references import JointReference

__all__ = ["LinkReference", "Scenario", "paper_cases", "arm_cases", "cases_for", "design_pose",
           "CASE_NAMES", "STEP_HEIGHT", "SINE_AMPLITUDE", "RANGE_FRACTION", "BANDWIDTH"]

STEP_HEIGHT = 0.7854  # rad, paper Section 4
#: The largest share of a joint's range a default step or sine amplitude takes
RANGE_FRACTION = 0.25
SINE_AMPLITUDE = 0.7854  # rad
#: The closed-loop bandwidth (rad/s) of the per-arm designs (sim.controllers.arm_design), which
#: sizes the default steps to the velocity limits
BANDWIDTH = 10.0
CASE_NAMES = ("I", "II", "III")


@dataclass(frozen=True)
class LinkReference:
    """``q_r(t) = offset + amplitude sin(omega t + phase)`` in rad, t in s."""

    offset: float = 0.0
    amplitude: float = 0.0
    omega: float = 1.0
    phase: float = 0.0

    def __post_init__(self):
        for name in ("offset", "amplitude", "omega", "phase"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"reference {name} = {value!r} must be finite")

    @property
    def is_step(self) -> bool:
        """A constant reference, i.e. a step applied at t = 0."""
        return self.amplitude == 0.0

    def evaluate(self, t: np.ndarray) -> np.ndarray:
        """``q_r`` at the times ``t`` (rad)."""
        t = np.asarray(t, dtype=float)
        if self.amplitude == 0.0:
            return np.full(t.shape, self.offset)
        return self.offset + self.amplitude * np.sin(self.omega * t + self.phase)

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_r, dq_r, ddq_r)`` at the times ``t`` (s), each of shape ``t.shape``:
        ``a w cos(w t + phi)`` and ``-a w^2 sin(w t + phi)`` are the rates (0 for a step)."""
        t = np.asarray(t, dtype=float)
        if self.amplitude == 0.0:
            return np.full(t.shape, self.offset), np.zeros(t.shape), np.zeros(t.shape)
        angle = self.omega * t + self.phase
        return (self.offset + self.amplitude * np.sin(angle),
                self.amplitude * self.omega * np.cos(angle),
                -self.amplitude * self.omega**2 * np.sin(angle))


@dataclass(frozen=True)
class Scenario:
    """One case: a reference per link and the initial state ``x0 = [q0, dq0]``.

    ``references`` holds a :class:`~sim.core.references.JointReference` per joint: a sine or
    step :class:`LinkReference`, which the engine evaluates itself, or a reference given as
    samples (:class:`~sim.core.references.ViaPoints`, :class:`~sim.core.references.Recorded`),
    which it takes from its reference stream (:attr:`streamed`)."""

    name: str
    description: str
    references: tuple[JointReference, ...]
    q0: tuple[float, ...]

    @property
    def n(self) -> int:
        return len(self.references)

    @property
    def x0(self) -> np.ndarray:
        """Initial state ``[q0, 0]`` (rad, rad/s), shape (2n,)."""
        return np.concatenate([np.asarray(self.q0, dtype=float), np.zeros(self.n)])

    @property
    def step_links(self) -> list[int]:
        """0-based indices of the links whose reference is a step of non-zero height (a
        constant reference equal to the start angle holds the link: it has no rise, settling
        or overshoot to measure)."""
        return [i for i, r in enumerate(self.references)
                if isinstance(r, LinkReference) and r.is_step and r.offset != self.q0[i]]

    @property
    def streamed(self) -> bool:
        """Whether a reference is not a :class:`LinkReference` (via points, a recording):
        the engine then needs the reference stream, :meth:`sample` at its times."""
        return not all(isinstance(r, LinkReference) for r in self.references)

    def reference_angles(self, t) -> np.ndarray:
        """``q_r`` at the times ``t`` (N,), shape (N, n), rad."""
        return np.column_stack([r.evaluate(t) for r in self.references])

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q_r, dq_r, ddq_r)`` at the times ``t`` (N,), each of shape (N, n) (rad, rad/s,
        rad/s^2; m for a prismatic joint)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        columns = [r.sample(t) for r in self.references]
        return tuple(np.column_stack([c[k] for c in columns]) for k in range(3))


def paper_cases(n: int = 2, sine_start: float = math.pi / 2, sine_phase: float = 0.0,
                sine_offset: float = 0.0) -> dict[str, Scenario]:
    """Cases I-III for an ``n``-link arm (see module docstring).

    Parameters
    ----------
    sine_start : float
        Initial angle (rad) of the links that follow the sine.
    sine_phase, sine_offset : float
        Phase (rad) and offset (rad) of the sine reference; 0 as printed.
    """
    step = LinkReference(offset=STEP_HEIGHT)
    sine = LinkReference(offset=sine_offset, amplitude=SINE_AMPLITUDE, phase=sine_phase)
    layouts = {
        "I": ([True] * n, "all links step to 0.7854 rad"),
        "II": ([True] + [False] * (n - 1), "link 1 steps, the others follow 0.7854 sin(t)"),
        "III": ([False] * (n - 1) + [True], f"link {n} steps, the others follow 0.7854 sin(t)"),
    }
    cases = {}
    for name, (steps, text) in layouts.items():
        refs = tuple(step if is_step else sine for is_step in steps)
        q0 = tuple(0.0 if is_step else sine_start for is_step in steps)
        cases[name] = Scenario(name=name, description=text, references=refs, q0=q0)
    return cases


def design_pose(model) -> np.ndarray:
    """``q*`` (n,): the centre of each joint's position range, 0 where a limit is missing."""
    limits = model.limits
    lower, upper = np.array(limits.lower, dtype=float), np.array(limits.upper, dtype=float)
    centre = np.zeros(model.n)
    bounded = np.isfinite(lower) & np.isfinite(upper)
    centre[bounded] = (lower[bounded] + upper[bounded]) / 2
    return centre


def arm_cases(model) -> dict[str, Scenario]:
    """Cases I-III fitted to ``model``'s limits (module docstring)."""
    n, limits = model.n, model.limits
    span = np.array(limits.upper, dtype=float) - np.array(limits.lower, dtype=float)
    velocity = np.array(limits.velocity, dtype=float)
    q0 = design_pose(model)
    height = np.minimum(STEP_HEIGHT, np.where(np.isfinite(span), RANGE_FRACTION * span, STEP_HEIGHT))
    height = np.minimum(height, np.where(np.isfinite(velocity) & (velocity > 0),
                                         math.e * velocity / BANDWIDTH, STEP_HEIGHT))
    amplitude = np.minimum(height, np.where(np.isfinite(velocity), velocity / 2, SINE_AMPLITUDE))
    layouts = {
        "I": ([True] * n, "every joint steps up from the design pose"),
        "II": ([True] + [False] * (n - 1), "joint 1 steps, the others follow a sine about the "
                                           "design pose"),
        "III": ([False] * (n - 1) + [True], f"joint {n} steps, the others follow a sine about "
                                            "the design pose"),
    }
    cases = {}
    for name, (steps, text) in layouts.items():
        refs = tuple(LinkReference(offset=float(q0[i] + height[i])) if is_step else
                     LinkReference(offset=float(q0[i]), amplitude=float(amplitude[i]))
                     for i, is_step in enumerate(steps))
        cases[name] = Scenario(name=name, description=text, references=refs,
                               q0=tuple(float(v) for v in q0))
    return cases


def cases_for(model, sine_start: float = math.pi / 2) -> dict[str, Scenario]:
    """The paper's cases on the paper's arm (:attr:`~sim.core.model.Model.is_paper_arm`),
    with the reading's ``sine_start``; their analogues fitted to the limits on any other."""
    return paper_cases(model.n, sine_start=sine_start) if model.is_paper_arm else arm_cases(model)

"""A simulated run and its status: completed, or diverged at a time for a reason.

The one run record is :class:`Trajectory` (what the engine returns). What is layered on it:
:class:`sim.studies.common.runs.RunResult` adds what ran (case, law, reading, backend) and
the reference; :class:`sim.core.saved_runs.StoredRun` is a trajectory file read back (the
angles, the reference and the arm's kinematics); :class:`sim.core.metrics.RunMetrics` are a
run's measures. Both run records name their signals as python-control's time responses do:
``traj["q1"]`` (rad), ``traj["dq2"]`` (rad/s), ``traj["u1"]`` (N m), ``traj.signal_names``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

__all__ = ["RunStatus", "Trajectory", "SimulationDiverged", "first_divergence", "run_status",
           "divergence_reason", "NamedSignals"]

_SIGNAL = re.compile(r"([a-z_]+?)([1-9][0-9]*)")


class NamedSignals:
    """Signals by name: ``"t"`` and ``<group><i>`` for the groups of :meth:`_groups`
    (``i`` from 1, the joint or state index), e.g. ``traj["q1"]`` is ``traj.q[:, 0]``."""

    def _groups(self) -> dict:
        """``{group: (rows, count) array}`` of the record's per-joint signals."""
        raise NotImplementedError

    @property
    def signal_names(self) -> tuple:
        """``("t", "q1", ..., "qn", "dq1", ...)``: every signal :meth:`__getitem__` gives."""
        return ("t",) + tuple(f"{g}{i + 1}" for g, a in self._groups().items()
                              for i in range(a.shape[1]))

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        match = _SIGNAL.fullmatch(name) if isinstance(name, str) else None
        groups = self._groups()
        if match and match.group(1) in groups and int(match.group(2)) <= groups[match.group(1)].shape[1]:
            return groups[match.group(1)][:, int(match.group(2)) - 1]
        raise KeyError(f"no signal {name!r}; there are {', '.join(self.signal_names)}")


@dataclass(frozen=True)
class RunStatus:
    """Whether a run completed its horizon.

    Attributes
    ----------
    diverged_at : float or None
        Time (s) of the first sample that left the divergence bound; None if the
        run completed.
    reason : str
        Why the run counts as diverged (empty if it completed).
    """

    diverged_at: float | None = None
    reason: str = ""

    @property
    def completed(self) -> bool:
        return self.diverged_at is None

    def message(self, controller: str, case: str) -> str:
        """``"<controller> diverged in case <case> at t = ... s (<reason>)"``."""
        if self.completed:
            return f"{controller} completed case {case}"
        return f"{controller} diverged in case {case} at t = {self.diverged_at:.4f} s ({self.reason})"


class SimulationDiverged(RuntimeError):
    """Raised by :meth:`Trajectory.require_completed` for a run that diverged."""

    def __init__(self, status: RunStatus, controller: str, case: str):
        self.status, self.controller, self.case = status, controller, case
        super().__init__(status.message(controller, case))


@dataclass(frozen=True)
class Trajectory(NamedSignals):
    """One simulated run.

    Its signals by name (:class:`NamedSignals`): ``t``, ``q<i>``, ``dq<i>`` (N+1 samples),
    ``u<i>`` (N), ``xi<i>`` (N+1) and, with a hardware profile, ``u_cmd<i>`` (N).

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample times ``k dt`` (s).
    x : ndarray (N+1, 2n)
        States ``[q, dq]`` (rad, rad/s) at the sample times.
    u : ndarray (N, n)
        Torques (N m); ``u[k]`` is held on ``[t[k], t[k+1])``.
    xi : ndarray (N+1, n_xi)
        The controller's integrator states.
    dt : float
        The control step (s).
    status : RunStatus
        Completed, or where and why the run diverged.
    metrics : sim.core.metrics.RunMetrics, optional
        The run's measures, accumulated over every step (not only the kept samples).
    u_cmd : ndarray (N, n), optional
        The torques the law commanded (before saturation and delay); ``u`` is applied.
    save_every : int
        The samples kept are every ``save_every``-th step's (``t[j] = j save_every dt``);
        ``u[j]`` is then the torque held on ``[t[j], t[j] + dt)``.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    xi: np.ndarray
    dt: float
    status: RunStatus = RunStatus()
    metrics: object = None
    u_cmd: np.ndarray | None = None
    save_every: int = 1

    @property
    def n(self) -> int:
        return self.u.shape[1]

    def _groups(self) -> dict:
        groups = {"q": self.q, "dq": self.dq, "u": self.u, "xi": self.xi}
        return groups if self.u_cmd is None else {**groups, "u_cmd": self.u_cmd}

    @property
    def q(self) -> np.ndarray:
        """Joint angles (N+1, n), rad."""
        return self.x[:, : self.n]

    @property
    def dq(self) -> np.ndarray:
        """Joint rates (N+1, n), rad/s."""
        return self.x[:, self.n:]

    def require_completed(self, controller: str, case: str) -> "Trajectory":
        """``self``, or raise :class:`SimulationDiverged` naming controller, case and time."""
        if not self.status.completed:
            raise SimulationDiverged(self.status, controller, case)
        return self


def first_divergence(t: np.ndarray, x: np.ndarray, bound: float) -> float | None:
    """Time of the first sample with a non-finite state or ``|x_i| > bound``, else None."""
    if max(x.max(), -x.min()) <= bound:  # also False for NaN: fast path for a good run
        return None
    peak = np.abs(x).max(axis=1)  # NaN propagates through max
    hits = np.flatnonzero(~(peak <= bound))
    return float(t[hits[0]]) if hits.size else None


def divergence_reason(bound: float) -> str:
    """The reason a diverged run gives."""
    return f"|q| or |dq| above {bound:g}, or not finite"


def run_status(t: np.ndarray, x: np.ndarray, bound: float) -> RunStatus:
    """The engine's divergence rule, applied to a kept trajectory: a sample with a non-finite
    state or ``|q_i|``, ``|dq_i|`` above ``bound`` (rad, rad/s) ends the run's validity. (The
    engine applies it inside the loop, :mod:`sim.engine.online_metrics`, to every sample,
    kept or not.)"""
    when = first_divergence(t, x, bound)
    if when is None:
        return RunStatus()
    return RunStatus(when, divergence_reason(bound))

"""The controller protocol and the design helpers every controller shares.

A controller is designed once (gains from the nominal model) and then stated
symbolically in CasADi, so that the engine can fold it into one compiled
closed loop. At every control step ``t_k`` the engine evaluates

    u_k = output(x_k, xi_k, ref(t_k))                      (held over the step)

and integrates the plant together with the controller's own states ``xi``,

    d xi / dt = integrand(x, xi, ref(t), u_k),

with the same RK4 step as the plant. ``x = [q; dq]`` (rad, rad/s), ``u``
(N m), ``ref`` a :class:`ReferenceSample`.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import casadi as ca
import control
import numpy as np

__all__ = ["ReferenceSample", "Controller", "ControllerSpec", "LinearModel", "Gains",
           "augment_with_integrator", "lqr_gain", "switching", "check_positive",
           "check_nonnegative", "check_choice"]


@dataclass(frozen=True)
class ReferenceSample:
    """Desired joint angles and their derivatives at one instant (CasADi, shape (n, 1)).

    Attributes
    ----------
    q, dq, ddq : casadi.SX or MX
        ``q_r`` (rad), ``dq_r`` (rad/s), ``ddq_r`` (rad/s^2).
    """

    q: Any
    dq: Any
    ddq: Any

    @property
    def x(self):
        """Reference state ``[q_r; dq_r]``."""
        return ca.vertcat(self.q, self.dq)


@runtime_checkable
class Controller(Protocol):
    """A designed control law, stated in CasADi expressions.

    Attributes
    ----------
    name : str
        Short name, e.g. ``"ismc"``.
    n_states : int
        Number of the controller's own integrator states ``xi``.
    """

    name: str
    n_states: int

    def initial_state(self, x0, ref0: ReferenceSample):
        """``xi(0)`` from the initial plant state and reference, shape (n_states, 1)."""

    def output(self, x, xi, ref: ReferenceSample):
        """Control torque ``u`` (N m), shape (n, 1)."""

    def integrand(self, x, xi, ref: ReferenceSample, u):
        """``d xi / dt`` (shape (n_states, 1)); ``u`` is the torque held over the step."""


class Gains:
    """Mixin for controllers whose numeric gains may become runtime inputs.

    A controller stores its gains in ``self.gains`` (name -> 2-D array) and reads
    them in its law through :meth:`gain`. Normally that returns the numbers, which
    the engine then bakes into the compiled code. :meth:`with_symbolic_gains`
    returns a copy whose :meth:`gain` returns slices of one symbol ``theta``
    instead, so that sweeps and tuning change gains without recompiling. The
    order of ``theta`` is that of :meth:`gain_vector`: gains in dictionary order,
    each flattened column-major.
    """

    gains: dict
    _symbolic_gains: dict | None = None

    def gain(self, name: str):
        """Gain ``name`` as a CasADi matrix (numeric, or symbolic in a symbolic copy)."""
        if self._symbolic_gains is not None:
            return self._symbolic_gains[name]
        return ca.DM(self.gains[name])

    def optional_gain(self, name: str):
        """:meth:`gain` if the controller has it, else None (e.g. no boundary layer)."""
        return self.gain(name) if name in self.gains else None

    def gain_vector(self) -> np.ndarray:
        """All gains flattened (column-major), in dictionary order."""
        parts = [np.asarray(v, dtype=float).ravel(order="F") for v in self.gains.values()]
        return np.concatenate(parts) if parts else np.zeros(0)

    def _slices(self):
        """``(name, start, rows, cols)`` of each gain inside :meth:`gain_vector`."""
        offset = 0
        for name, value in self.gains.items():
            rows, cols = np.shape(value)
            yield name, offset, rows, cols
            offset += rows * cols

    def with_symbolic_gains(self):
        """``(copy, theta)``: a copy reading its gains from the SX symbol ``theta``."""
        theta = ca.SX.sym("theta", self.gain_vector().size)
        twin = copy.copy(self)
        twin._symbolic_gains = {name: ca.reshape(theta[i: i + r * c], r, c)
                                for name, i, r, c in self._slices()}
        return twin, theta

    def with_gains(self, **updates) -> "Gains":
        """A numeric copy with the named gains replaced (same shapes)."""
        for name, value in updates.items():
            if np.shape(value) != np.shape(self.gains[name]):
                raise ValueError(f"gain {name} must have shape {np.shape(self.gains[name])}, "
                                 f"got {np.shape(value)}")
        twin = copy.copy(self)
        twin.gains = {**self.gains, **{k: np.asarray(v, dtype=float) for k, v in updates.items()}}
        return twin

    def with_gain_vector(self, theta) -> "Gains":
        """A numeric copy with its gains replaced by those in ``theta`` (same order)."""
        theta = np.asarray(theta, dtype=float).ravel()
        if theta.size != self.gain_vector().size:
            raise ValueError(f"gain vector must have {self.gain_vector().size} entries, got {theta.size}")
        twin = copy.copy(self)
        twin.gains = {name: theta[i: i + r * c].reshape((r, c), order="F")
                      for name, i, r, c in self._slices()}
        return twin


@dataclass(frozen=True)
class ControllerSpec:
    """Registry entry of one controller module: its settings class and its design."""

    name: str
    title: str
    settings: type
    design: Any  # callable(settings, model, linear: LinearModel) -> Controller


@dataclass(frozen=True)
class LinearModel:
    """``dx/dt = A x + B u``, ``y = C x + D u`` at an operating point (paper eqs. 7-8).

    Attributes
    ----------
    A : ndarray (2n, 2n)
    B : ndarray (2n, n)
    C : ndarray (n, 2n)
        Output matrix selecting the joint angles.
    D : ndarray (n, n)
    source : str
        Where A and B come from, e.g. ``"exact Jacobian at x = 0"``.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    source: str

    @property
    def n(self) -> int:
        return self.B.shape[1]


def augment_with_integrator(linear: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """``A~ = [[A, 0], [-C, 0]]``, ``B~ = [[B], [-D]]`` for ``dx_e/dt = r - C x`` (eq. 20)."""
    n_x, n_y = linear.A.shape[0], linear.C.shape[0]
    A_aug = np.block([[linear.A, np.zeros((n_x, n_y))], [-linear.C, np.zeros((n_y, n_y))]])
    B_aug = np.vstack([linear.B, -linear.D])
    return A_aug, B_aug


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """State-feedback gain ``K = R^-1 B^T P`` of ``u = -K x`` with ``P`` from the CARE
    ``A^T P + P A - P B R^-1 B^T P + Q = 0`` (eqs. 21, 28), via ``control.lqr``."""
    K, _, _ = control.lqr(A, B, Q, R)
    return np.asarray(K)


def switching(s, phi=None):
    """``sign(s)``, or ``sat(s / phi)`` for a boundary layer ``phi`` (elementwise; ``phi``
    a number or a CasADi column, None for no boundary layer)."""
    if phi is None:
        return ca.sign(s)
    return ca.fmin(ca.fmax(s / phi, -1.0), 1.0)


def check_positive(owner: str, **values: float) -> None:
    """Raise ValueError unless every value is finite and > 0."""
    for name, value in values.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{owner}.{name} = {value!r} must be finite and > 0")


def check_nonnegative(owner: str, **values: float) -> None:
    """Raise ValueError unless every value is finite and >= 0."""
    for name, value in values.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{owner}.{name} = {value!r} must be finite and >= 0")


def check_choice(owner: str, name: str, value: str, choices: tuple[str, ...]) -> None:
    """Raise ValueError unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{owner}.{name} = {value!r}; choose from {list(choices)}")

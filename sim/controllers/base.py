"""The controller protocol: what the engine asks of every control law.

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

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import casadi as ca

from sim.controllers.spec import ControllerSpec

__all__ = ["ReferenceSample", "Controller", "ControllerSpec"]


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

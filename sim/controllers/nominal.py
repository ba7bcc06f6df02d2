"""The nominal model's torques, as the model-based laws use them.

With the nominal parameters ``p`` a law was designed with (:mod:`sim.core.model`),

    tau_id(q, dq, a) = M(q) a + V(q, dq) + G(q) + F(dq)      (inverse dynamics)

where ``F(dq) = b . dq + fc . sign(dq)`` is the model's own joint friction (a URDF's
``<dynamics damping friction>``), at the measured rate. A model without friction terms
(the planar arms) has no ``F``: the expressions are then exactly ``M a + V + G``, with no
added zero, so that the paper's laws compile to the same code as before.
A hardware profile's friction is not the model's: the laws do not know it.

Cancelling the model's friction matters on arms whose URDF damping dominates a light
joint: xArm7's last joint has ``b / M_77 = 2 / 1.4e-4 = 1.4e4`` 1/s, and a law that leaves
it in the loop moves that joint with a time constant of about ``b / (M K_p)``, 140 s for
computed torque at 10 rad/s, instead of 0.6 s.
"""
from __future__ import annotations

import casadi as ca

__all__ = ["NominalDynamics"]


class NominalDynamics:
    """``M``, ``V``, ``G`` and (if the model has it) ``F`` of ``model`` at its parameters."""

    def __init__(self, model):
        self.n = model.n
        self.p = model.p
        self._M, self._V, self._G = (model.functions[k] for k in ("M", "V", "G"))
        self._F = model.functions.get("friction")

    def inertia(self, q):
        """``M(q)`` (n, n), kg m^2."""
        return self._M(q, self.p)

    def gravity(self, q):
        """``G(q)`` (n, 1), N m."""
        return self._G(q, self.p)

    def friction(self, dq):
        """``F(dq)`` (n, 1), N m, or None for a model without friction terms."""
        return None if self._F is None else self._F(dq, self.p)

    def coriolis(self, q, dq):
        """``V(q, dq) = C(q, dq) dq`` (n, 1), N m."""
        return self._V(q, dq, self.p)

    def with_friction(self, tau, dq):
        """``tau + F(dq)``, or ``tau`` itself for a model without friction terms."""
        friction = self.friction(dq)
        return tau if friction is None else tau + friction

    def inverse_dynamics(self, q, dq, acceleration, M=None):
        """``tau_id = M(q) a + V(q, dq) + G(q) + F(dq)`` (n, 1), N m; ``M`` if the caller
        has already evaluated ``M(q)``."""
        M = self.inertia(q) if M is None else M
        return self.with_friction(ca.mtimes(M, acceleration) + self.coriolis(q, dq)
                                  + self.gravity(q), dq)

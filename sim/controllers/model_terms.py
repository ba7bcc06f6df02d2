"""The nominal model's terms in a law: what each law carries, and the feedforward of what
it lacks.

**The terms.** With the nominal parameters ``p`` a law was designed with
(:mod:`sim.core.model`),

    tau_id(q, dq, a) = M(q) a + V(q, dq) + G(q) + F(dq)      (inverse dynamics)

where ``F(dq) = b . dq + fc . sign(dq)`` is the model's own joint friction (a URDF's
``<dynamics damping friction>``), at the measured rate (:class:`NominalDynamics`). A model
without friction terms (the planar arms) has no ``F``: the expressions are then exactly
``M a + V + G``, with no added zero, so that the paper's laws compile to the same code as
before. A hardware profile's friction is not the model's: the laws do not know it.

Cancelling the model's friction matters on arms whose URDF damping dominates a light
joint: xArm7's last joint has ``b / M_77 = 2 / 1.4e-4 = 1.4e4`` 1/s, and a law that leaves
it in the loop moves that joint with a time constant of about ``b / (M K_p)``, 140 s for
computed torque at 10 rad/s, instead of 0.6 s.

**The same feedforward for every law**, for a comparison of the feedback laws alone. The laws
differ in how much of the model they carry: ISMC, computed torque and super-twisting the whole
inverse dynamics at the measured state; the per-arm LQRT ``G + F``; OISMC with its
compensation ``V + G + F``; the paper's LQRT and OISMC nothing. A law reports what it carries
as ``model_terms``, a subset of ``{"M", "V", "G", "F"}``. :class:`WithFeedforward` adds what it
lacks of a chosen set:

- ``"gravity"``: ``G(q) + F(dq)`` at the measured state (the static load and the model's joint
  friction), for the laws that lack them;
- ``"inverse-dynamics"``: the reference's inverse dynamics, each term the law lacks of

      tau_ff = M(q_r) ddq_r + V(q_r, dq_r) + G(q_r) + F(dq_r),

  so that every law's torque holds all four terms, from its own model (measured state) where
  it has them, else from the reference (the textbook feedforward of a tracking controller).

The designs are not changed: a gain designed without the term stays as designed, so the added
term acts on top of it. With ``"as-designed"`` (the default) nothing is added.
"""
from __future__ import annotations

import casadi as ca

from sim.controllers.base import ReferenceSample
from sim.controllers.spec import FEEDFORWARDS

__all__ = ["NominalDynamics", "FEEDFORWARDS", "WithFeedforward", "with_feedforward"]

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


_WANTED = {"as-designed": frozenset(), "gravity": frozenset({"G", "F"}),
           "inverse-dynamics": frozenset({"M", "V", "G", "F"})}


def with_feedforward(controller, kind: str, model):
    """``controller`` itself when it lacks nothing of ``kind``'s terms, else wrapped in
    :class:`WithFeedforward`."""
    if kind not in _WANTED:
        raise ValueError(f"feedforward {kind!r}: choose from {list(FEEDFORWARDS)}")
    missing = _WANTED[kind] - frozenset(getattr(controller, "model_terms", frozenset()))
    return WithFeedforward(controller, kind, missing, model) if missing else controller


class WithFeedforward:
    """``controller`` with the torque of the model terms ``missing`` added (module docstring);
    everything else (states, gains, settings) is the controller's."""

    def __init__(self, controller, kind: str, missing: frozenset, model):
        self.inner, self.kind, self.missing = controller, kind, frozenset(missing)
        self._model, self._nominal = model, NominalDynamics(model)
        self.model_terms = frozenset(getattr(controller, "model_terms", frozenset())) | self.missing
        if hasattr(controller, "linear_output"):  # only where the law has one
            self.linear_output = self._linear_output

    def __getattr__(self, name):  # name, n_states, gains, settings, gain_vector, surface ...
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def _rewrap(self, inner):
        return WithFeedforward(inner, self.kind, self.missing, self._model)

    def with_symbolic_gains(self):
        twin, theta = self.inner.with_symbolic_gains()
        return self._rewrap(twin), theta

    def with_gains(self, **updates):
        return self._rewrap(self.inner.with_gains(**updates))

    def with_gain_vector(self, theta):
        return self._rewrap(self.inner.with_gain_vector(theta))

    def feedforward(self, x, ref: ReferenceSample):
        """The added torque (n, 1), N m."""
        nominal, n = self._nominal, self._nominal.n
        if self.kind == "gravity":
            q, dq = x[:n], x[n:]
        else:
            q, dq = ref.q, ref.dq
        tau = ca.DM.zeros(n)
        if "M" in self.missing:
            tau = tau + ca.mtimes(nominal.inertia(q), ref.ddq)
        if "V" in self.missing:
            tau = tau + nominal.coriolis(q, dq)
        if "G" in self.missing:
            tau = tau + nominal.gravity(q)
        if "F" in self.missing:
            tau = nominal.with_friction(tau, dq)
        return tau

    def initial_state(self, x0, ref0: ReferenceSample):
        return self.inner.initial_state(x0, ref0)

    def output(self, x, xi, ref: ReferenceSample):
        return self.inner.output(x, xi, ref) + self.feedforward(x, ref)

    def _linear_output(self, x, xi, ref: ReferenceSample, **options):
        return self.inner.linear_output(x, xi, ref, **options) + self.feedforward(x, ref)

    def integrand(self, x, xi, ref: ReferenceSample, u):
        return self.inner.integrand(x, xi, ref, u)

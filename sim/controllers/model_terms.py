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

**Where the friction is evaluated.** At the measured rate ``F(dq)`` is a velocity feedback
that undoes the joint's damping, and its Coulomb part a relay on the measured ``sign(dq)``:
held over a step or a period, on a light joint with heavy friction both inject energy (on
xArm7 computed torque let joint 7 drift 3 rad from its target in 10 s, super-twisting wound
up and diverged at 0.3 s). The per-arm designs therefore give the laws a ``friction_band``
and evaluate the friction at Slotine and Li's *reference velocity*

    w = dq_r + Lambda (q_r - q),      Lambda = BANDWIDTH (10 1/s),

    F_c(q, w) = b . w + fc . sat(w / (Lambda e_b)),     sat(x) = max(-1, min(1, x)),

with ``e_b`` the band (rad per joint, :func:`sim.controllers.arm_design.friction_bands`).
On a plant equal to the model the viscous part then leaves the joint's own damping in the
loop and adds ``b (de + Lambda e)``: the error gains the pole ``-Lambda`` and the damping
``b``, which no sampling can turn against it (``w`` holds no measured rate). The Coulomb part
cancels the friction fully once ``|e| > e_b`` (at rest), and is a stiffness ``fc / e_b``
within the band, which the band keeps within what the loop's lag holds. (J.-J. E. Slotine,
W. Li, "On the adaptive control of robot manipulators", *Int. J. Robotics Research* 6(3),
1987: the reference velocity ``dq_r`` in every velocity-dependent term; B. Armstrong-
Helouvry, P. Dupont, C. Canudas de Wit, "A survey of models, analysis tools and
compensation methods for the control of machines with friction", *Automatica* 30(7), 1994.)
Without a band (``friction_band = None``, the laws' default) the friction is ``F(dq)`` at the
measured rate, as before.

**The same feedforward for every law**, for a comparison of the feedback laws alone. The laws
differ in how much of the model they carry: ISMC, computed torque and super-twisting the whole
inverse dynamics at the measured state; the per-arm LQRT ``V + G + F``; OISMC with its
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

import math

import casadi as ca
import numpy as np

from sim.controllers.base import ReferenceSample
from sim.controllers.spec import FEEDFORWARDS
from sim.core.scenarios import BANDWIDTH

__all__ = ["NominalDynamics", "REFERENCE_SLOPE", "friction_coefficients",
           "check_friction_band", "FEEDFORWARDS", "WithFeedforward", "with_feedforward"]

#: ``Lambda`` (1/s) of the reference velocity ``w = dq_r + Lambda e`` (module docstring): the
#: per-arm designs' bandwidth.
REFERENCE_SLOPE = BANDWIDTH


def friction_coefficients(model):
    """``(b, fc)``, each (n, 1): the viscous (N m s/rad) and Coulomb (N m) coefficients of the
    model's friction ``F(dq) = b . dq + fc . sign(dq)``, read from ``F`` itself
    (``b = F(2) - F(1)``, ``fc = 2 F(1) - F(2)``, at every joint's rate at once); None for a
    model without friction terms."""
    friction = model.functions.get("friction")
    if friction is None:
        return None
    one = ca.DM.ones(model.n)
    at_one, at_two = friction(one, model.p), friction(2 * one, model.p)
    return at_two - at_one, 2 * at_one - at_two


def check_friction_band(owner: str, band) -> None:
    """Raise ValueError unless ``band`` (a settings' ``friction_band``) is None or a tuple of
    finite values >= 0 (rad)."""
    if band is None:
        return
    if not isinstance(band, tuple) or not all(
            isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in band):
        raise ValueError(f"{owner}.friction_band = {band!r}: None or a tuple of finite values "
                         f">= 0 (rad per joint)")


class NominalDynamics:
    """``M``, ``V``, ``G`` and (if the model has it) ``F`` of ``model`` at its parameters.

    ``friction_band`` (n floats, rad, or None): with it the friction is evaluated at the
    reference velocity, with the Coulomb part saturated within the band (module docstring);
    without it at the measured rate.
    """

    def __init__(self, model, friction_band=None):
        self.n = model.n
        self.p = model.p
        self._M, self._V, self._G = (model.functions[k] for k in ("M", "V", "G"))
        self._F = model.functions.get("friction")
        self._band = None
        if self._F is not None and friction_band is not None:
            band = np.asarray(friction_band, dtype=float).reshape(-1)
            if band.shape != (model.n,) or not np.all(np.isfinite(band) & (band >= 0)):
                raise ValueError(f"friction_band must be {model.n} finite values >= 0 (rad), "
                                 f"got {friction_band!r}")
            self._band = band
            self._b, self._fc = friction_coefficients(model)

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

    def compensation(self, q, dq, ref: ReferenceSample):
        """The law's friction torque (n, 1), N m: ``F(dq)`` at the measured rate, or with a
        band ``F_c`` at the reference velocity ``w = dq_r + Lambda (q_r - q)`` (module
        docstring); None for a model without friction terms."""
        if self._band is None:
            return self.friction(dq)
        w = ref.dq + REFERENCE_SLOPE * (ref.q - q)
        # a joint without Coulomb friction (fc = 0) has band 0: any width gives 0 there
        width = ca.DM(np.where(self._band > 0, REFERENCE_SLOPE * self._band, 1.0))
        return self._b * w + self._fc * ca.fmax(-1, ca.fmin(1, w / width))

    def with_friction(self, tau, q, dq, ref: ReferenceSample):
        """``tau`` plus the law's friction torque (:meth:`compensation`), or ``tau`` itself
        for a model without friction terms."""
        friction = self.compensation(q, dq, ref)
        return tau if friction is None else tau + friction

    def inverse_dynamics(self, q, dq, acceleration, ref: ReferenceSample, M=None):
        """``tau_id = M(q) a + V(q, dq) + G(q) + F`` (n, 1), N m, with the friction ``F`` of
        :meth:`compensation`; ``M`` if the caller has already evaluated ``M(q)``."""
        M = self.inertia(q) if M is None else M
        return self.with_friction(ca.mtimes(M, acceleration) + self.coriolis(q, dq)
                                  + self.gravity(q), q, dq, ref)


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
            friction = nominal.friction(dq)
            tau = tau if friction is None else tau + friction
        return tau

    def initial_state(self, x0, ref0: ReferenceSample):
        return self.inner.initial_state(x0, ref0)

    def output(self, x, xi, ref: ReferenceSample):
        return self.inner.output(x, xi, ref) + self.feedforward(x, ref)

    def _linear_output(self, x, xi, ref: ReferenceSample, **options):
        return self.inner.linear_output(x, xi, ref, **options) + self.feedforward(x, ref)

    def integrand(self, x, xi, ref: ReferenceSample, u):
        return self.inner.integrand(x, xi, ref, u)

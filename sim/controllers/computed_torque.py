"""Computed-torque control: inverse dynamics of the nominal model plus PD error feedback.

With the tracking error ``e = q_r - q`` and the nominal model's inertia ``M(q)``, Coriolis
and centripetal torque ``V(q, dq) = C(q, dq) dq`` and gravity torque ``G(q)``
(:mod:`sim.core.model`),

    tau = M(q) [ddq_r + K_d de/dt + K_p e] + V(q, dq) + G(q) + F(dq),

with ``F`` the model's own joint friction where it has one (:mod:`sim.controllers.model_terms`).
On a plant equal to the model, ``M(q) ddq + V + G + F = tau``, this cancels the dynamics: each
joint's error obeys the same decoupled linear equation

    d2e/dt2 + K_d de/dt + K_p e = 0,   K_p = wn^2,  K_d = 2 zeta wn,

with poles ``-zeta wn +- wn sqrt(zeta^2 - 1)``. For ``zeta = 1`` and a constant reference
from rest, ``e(t) = e(0) (1 + wn t) exp(-wn t)``: no overshoot, 2 % settling at about
``5.8 / wn``. The law has no states of its own. A hardware profile's friction is not the
model's and is not compensated: like any torque ``tau_d`` the model lacks, it is a
disturbance, and a constant one leaves a steady error of size ``|M^-1 tau_d| / K_p`` (no
integral action).

References: M. W. Spong, S. Hutchinson, M. Vidyasagar, *Robot Modeling and Control*
(Wiley, 2006), sec. 8.3 (inverse dynamics); B. Siciliano, L. Sciavicco, L. Villani,
G. Oriolo, *Robotics: Modelling, Planning and Control* (Springer, 2009), sec. 8.5.2.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from sim.controllers.arm_design import friction_design
from sim.controllers.base import ControllerSpec, ReferenceSample
from sim.controllers.gains import GainsMixin
from sim.controllers.model_terms import NominalDynamics, check_friction_band
from sim.core.checks import check_positive
from sim.core.linearisation import LinearModel

__all__ = ["ComputedTorqueSettings", "ComputedTorque", "design_computed_torque", "SPEC"]


@dataclass(frozen=True)
class ComputedTorqueSettings:
    """Closed-loop design of every joint's error: natural frequency and damping ratio.

    The defaults, ``wn = 10 rad/s`` and ``zeta = 1``, place both poles of each joint at
    -10 rad/s: critically damped (a step from rest does not overshoot), settling in about
    0.6 s, near ISMC's surface slope (alpha1 = 13 1/s). Because the inverse dynamics cancel
    the arm, the error dynamics, and so these defaults, are the same on every arm derived
    here; only the torque they take scales with the arm's inertia. The poles are far inside
    RK4's stability region (which reaches -2.79 on the real axis): ``lambda dt = -1e-3`` at
    the study's step of 1e-4 s and -1e-2 at a 1 kHz controller, where the zero-order hold
    (about half a period of delay, ``wn dt / 2`` rad of phase) is negligible too.

    Attributes
    ----------
    bandwidth : float
        Natural frequency ``wn`` of each joint's error (rad/s), > 0.
    damping : float
        Damping ratio ``zeta``, > 0 (1: critically damped).
    friction_band : tuple of float or None
        rad per joint: the model's friction is compensated at the reference velocity, its
        Coulomb part saturated within the band (:mod:`sim.controllers.model_terms`); None (the
        default) at the measured rate. The per-arm designs set it
        (:func:`sim.controllers.arm_design.friction_bands`).
    """

    bandwidth: float = 10.0
    damping: float = 1.0
    friction_band: tuple | None = None

    def __post_init__(self):
        check_friction_band("ComputedTorqueSettings", self.friction_band)
        check_positive("ComputedTorqueSettings", bandwidth=self.bandwidth, damping=self.damping)


class ComputedTorque(GainsMixin):
    """Computed-torque law; no states of its own; gains ``kp`` (1/s^2) and ``kd`` (1/s),
    (n, 1) each."""

    name = "computed_torque"
    #: the nominal model terms the law's torque carries (:mod:`sim.controllers.model_terms`)
    model_terms = frozenset({"M", "V", "G", "F"})
    n_states = 0

    def __init__(self, settings: ComputedTorqueSettings, model):
        self.settings = settings
        self.n = model.n
        wn, zeta = settings.bandwidth, settings.damping
        column = np.ones((model.n, 1))
        self.gains = {"kp": wn ** 2 * column, "kd": 2.0 * zeta * wn * column}
        self._nominal = NominalDynamics(model, settings.friction_band)

    def initial_state(self, x0, ref0: ReferenceSample):
        return ca.DM.zeros(0)

    def output(self, x, xi, ref: ReferenceSample):
        q, dq = x[: self.n], x[self.n:]
        e, de = ref.q - q, ref.dq - dq
        acceleration = ref.ddq + self.gain("kd") * de + self.gain("kp") * e
        return self._nominal.inverse_dynamics(q, dq, acceleration, ref)

    def integrand(self, x, xi, ref: ReferenceSample, u):
        return ca.DM.zeros(0)


def design_computed_torque(settings: ComputedTorqueSettings, model,
                           linear: LinearModel) -> ComputedTorque:
    """``K_p = wn^2``, ``K_d = 2 zeta wn`` per joint; ``linear`` is accepted for the common
    signature (the law needs no linear model)."""
    return ComputedTorque(settings, model)


def tunable(settings: ComputedTorqueSettings) -> dict:
    """The error's natural frequency and damping, each within a factor of about 3 and 2."""
    return {"bandwidth": (-0.5, 0.5), "damping": (-0.3, 0.3)}


SPEC = ControllerSpec(name="computed_torque", title="Computed torque",
                      settings=ComputedTorqueSettings, design=design_computed_torque,
                      tunable=tunable, arm_design=friction_design, color="tab:purple",
                      order=3)

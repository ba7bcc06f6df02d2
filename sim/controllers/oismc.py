"""Optimal integral sliding mode control, OISMC (paper eqs. 23-28, 32).

With the state error ``e = x - x_r`` (4 entries for 2 links: angles and rates;
see below for the sign) and the linear model (A, B),

    u_o = K e = -K_o e,  K_o = R_o^-1 B^T P_o, P_o from the Riccati equation (28)  (eq. 27)
    s   = F e(t) - F e(0) - int_0^t F (A e + B u_o) dt,   F = (B^T B)^-1 B^T     (eq. 25)
    u   = u_o - delta_o sign(s)                                                (eq. 24)

with ``Q_o = I4``, ``R_o = 0.05 I2``, ``delta_o = 5 I2``. The paper's ``K`` (eq. 27)
carries the minus sign; the stored gain is the LQR gain ``K_o = -K``, positive
definite in the usual sense, so that ``u_o = -K_o e``. Eq. (9) defines
``e = q_r - q``; with that sign, (24) and (27) are positive feedback. The proof
(30) uses ``de/dt = A e + B u``, i.e. ``e = x - x_r``, which is the default here
(``error_sign="state-minus-reference"``); ``"reference-minus-state"`` is the
literal eq. (9) and diverges. As printed there is no gravity or Coriolis term;
``compensation="gravity-coriolis"`` adds ``V(q, dq) + G(q)`` of the nominal model (and its
joint friction ``F(dq)`` where it has one, :mod:`sim.controllers.model_terms`).

On another arm (:mod:`sim.controllers.arm_design`) ``weights="bandwidth"`` puts the poles of
``A - B K_o`` near ``-bandwidth`` whatever the inertia, ``weights="limits"`` takes Bryson's
rule, and the per-arm design (:func:`arm_design`) adds the nominal ``V + G``, acts on
accelerations (``input_scale="inertia"``: ``u = M(q) u_o - delta_o sat(s / phi) + V + G``,
the LQR on ``(A, B M(q*))``, the surface in rad/s) and sizes ``delta_o`` to the stated torque
disturbance: ``ds/dt = M(q)^-1 (d - delta_o sat(s / phi))``, so ``delta_o > D`` dominates a
disturbance ``|d_i| <= D`` (N m) outside the layer.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from sim.controllers.arm_design import (
    BANDWIDTH,
    DISTURBANCE_BOUND,
    LoopTiming,
    bandwidth_weights,
    boundary_layer,
    friction_design,
    gravity_compensated,
    inverse_inertia_bounds,
    limit_weights,
)
from sim.controllers.base import ControllerSpec, ReferenceSample
from sim.controllers.design import check_boundary_layer, lqr_gain, switching
from sim.controllers.gains import GainsMixin
from sim.controllers.model_terms import NominalDynamics, check_friction_band
from sim.core.checks import check_choice, check_nonnegative, check_positive
from sim.core.linearisation import LinearModel

__all__ = ["OISMCSettings", "OISMC", "design_oismc", "SPEC", "ErrorSign", "Compensation"]

ErrorSign = Literal["state-minus-reference", "reference-minus-state"]
Compensation = Literal["none", "gravity-coriolis"]
Weights = Literal["uniform", "bandwidth", "limits"]
InputScale = Literal["none", "inertia"]


@dataclass(frozen=True)
class OISMCSettings:
    """OISMC weights (eq. 32) and readings of the paper.

    Attributes
    ----------
    q_weight, r_weight : float
        ``Q_o = q_weight I_{2n}``, ``R_o = r_weight I_n``.
    delta : float
        Switching gain ``delta_o`` (N m), > 0.
    boundary_layer : float or tuple of float
        0 for ``sign(s)``; ``phi > 0`` replaces it by ``sat(s / phi)`` (one for every joint,
        or one per joint).
    error_sign : {"state-minus-reference", "reference-minus-state"}
    compensation : {"none", "gravity-coriolis"}
    weights : {"uniform", "bandwidth", "limits"}
        ``Q_o = q_weight I``, ``R_o = r_weight I`` (eq. 32), or the arm's weights.
    compensated_design : bool
        With the compensation, design (and integrate the surface) on the plant it leaves
        (:func:`~sim.controllers.arm_design.gravity_compensated`) rather than on the
        linearisation as given (the per-arm design does; the paper's readings do not).
    bandwidth : float
        rad/s, > 0: the double pole of each joint's loop with ``weights="bandwidth"``.
    period : float
        s, >= 0: 0 designs ``K_o`` with the continuous Riccati equation (eq. 28); ``T > 0``
        with the discrete one for the law sampled every ``T``
        (:func:`~sim.controllers.design.lqr_gain`), as the per-arm design does under a
        sampled hardware profile.
    input_scale : {"none", "inertia"}
        ``"inertia"``: the law acts on accelerations, ``u = M(q) u_o - delta_o sat(s / phi) +
        ...`` with ``K_o`` designed on ``(A, B M(q*))`` (``R_o = I`` with the bandwidth
        weights: each joint a double integrator, its poles at ``-bandwidth`` whatever the
        inertia) and the surface of eq. (25) in rad/s (module docstring); ``"none"`` as
        printed.
    friction_band : tuple of float or None
        rad per joint: the model's friction is compensated at the reference velocity, its
        Coulomb part saturated within the band (:mod:`sim.controllers.model_terms`); None (the
        default) at the measured rate. The per-arm designs set it
        (:func:`sim.controllers.arm_design.friction_bands`).
    """

    q_weight: float = 1.0
    r_weight: float = 0.05
    delta: float = 5.0
    boundary_layer: float | tuple = 0.0
    error_sign: ErrorSign = "state-minus-reference"
    compensation: Compensation = "none"
    weights: Weights = "uniform"
    bandwidth: float = BANDWIDTH
    compensated_design: bool = False
    period: float = 0.0
    input_scale: InputScale = "none"
    friction_band: tuple | None = None

    def __post_init__(self):
        check_friction_band("OISMCSettings", self.friction_band)
        check_positive("OISMCSettings", q_weight=self.q_weight, r_weight=self.r_weight,
                       delta=self.delta, bandwidth=self.bandwidth)
        check_choice("OISMCSettings", "weights", self.weights, Weights)
        check_nonnegative("OISMCSettings", period=self.period)
        check_boundary_layer("OISMCSettings", self.boundary_layer)
        check_choice("OISMCSettings", "input_scale", self.input_scale, InputScale)
        check_choice("OISMCSettings", "error_sign", self.error_sign, ErrorSign)
        check_choice("OISMCSettings", "compensation", self.compensation, Compensation)


class OISMC(GainsMixin):
    """OISMC law; states ``xi = [int F (A e + B u_o) dt (n), F e(0) (n)]``; gains ``K_o``
    (n, 2n), with ``u_o = -K_o e``, and ``delta`` (n, 1)."""

    name = "oismc"

    def __init__(self, settings: OISMCSettings, model, linear: LinearModel, gain: np.ndarray):
        self.settings = settings
        self.n = model.n
        self.n_states = 2 * model.n
        self.gains = {"K_o": np.asarray(gain, dtype=float),
                      "delta": settings.delta * np.ones((model.n, 1))}
        phi = np.asarray(settings.boundary_layer, dtype=float).ravel() * np.ones(model.n)
        if (phi > 0).all():
            self.gains["phi"] = phi.reshape(model.n, 1)
        self.F = np.linalg.solve(linear.B.T @ linear.B, linear.B.T)
        self._A, self._B = linear.A, linear.B
        self._nominal = NominalDynamics(model, settings.friction_band)

    @property
    def model_terms(self) -> frozenset:
        """The nominal model terms the law's torque carries (:mod:`sim.controllers.model_terms`):
        ``V + G + F`` with the compensation, none as printed."""
        return (frozenset({"V", "G", "F"}) if self.settings.compensation == "gravity-coriolis"
                else frozenset())

    def error(self, x, ref: ReferenceSample):
        """``e`` of eqs. (24)-(25), shape (2n, 1)."""
        if self.settings.error_sign == "state-minus-reference":
            return x - ref.x
        return ref.x - x

    def nominal(self, e):
        """``u_o = K e = -K_o e`` (N m), eq. (27)."""
        return -ca.mtimes(self.gain("K_o"), e)

    def surface(self, x, xi, ref: ReferenceSample):
        """``s`` of eq. (25), shape (n, 1)."""
        return ca.mtimes(ca.DM(self.F), self.error(x, ref)) - xi[self.n:] - xi[: self.n]

    def initial_state(self, x0, ref0: ReferenceSample):
        Fe0 = ca.mtimes(ca.DM(self.F), self.error(x0, ref0))
        return ca.vertcat(ca.DM.zeros(self.n), Fe0)

    def output(self, x, xi, ref: ReferenceSample, switching_terms: bool = True):
        st = self.settings
        u = self.nominal(self.error(x, ref))
        if st.input_scale == "inertia":
            u = ca.mtimes(self._nominal.inertia(x[: self.n]), u)
        if switching_terms:
            u = u - self.gain("delta") * switching(self.surface(x, xi, ref),
                                                   self.optional_gain("phi"))
        if st.compensation == "gravity-coriolis":
            q, dq = x[: self.n], x[self.n:]
            u = self._nominal.with_friction(u + self._nominal.coriolis(q, dq)
                                            + self._nominal.gravity(q), q, dq, ref)
        return u

    def linear_output(self, x, xi, ref: ReferenceSample, inside_layer: bool = False):
        """What :mod:`sim.engine.stability` linearises: the law without ``delta_o sign(s)``,
        which has no derivative (and whose ``sat(s / phi)`` is bounded: it cannot make a run
        blow up, only chatter); with ``inside_layer`` (and a boundary layer) the law inside
        the layer, whose stability says whether the loop can rest there as sampled."""
        return self.output(x, xi, ref, switching_terms=inside_layer and "phi" in self.gains)

    def integrand(self, x, xi, ref: ReferenceSample, u):
        e = self.error(x, ref)
        rate = ca.mtimes(ca.DM(self._A), e) + ca.mtimes(ca.DM(self._B), self.nominal(e))
        return ca.vertcat(ca.mtimes(ca.DM(self.F), rate), ca.DM.zeros(self.n))


def design_oismc(settings: OISMCSettings, model, linear: LinearModel) -> OISMC:
    """LQR gain ``K_o`` on (A, B) with ``Q_o``, ``R_o`` from ``control.lqr`` (eqs. 26-28);
    with ``compensated_design`` (and the compensation) A is the compensated plant's
    (:func:`~sim.controllers.arm_design.gravity_compensated`), in the law's surface too."""
    if settings.compensation == "gravity-coriolis" and settings.compensated_design:
        linear = dataclasses.replace(linear, A=gravity_compensated(model, linear))
    inertia = model.M(linear.q_op) if settings.input_scale == "inertia" else None
    if inertia is not None:  # u_o acts on accelerations: u = M(q*) v at the design pose
        linear = dataclasses.replace(linear, B=linear.B @ inertia, D=linear.D @ inertia)
    if settings.weights == "bandwidth":
        Q, R = bandwidth_weights(model, linear.q_op, settings.bandwidth, integral=False)
        if inertia is not None:
            R = np.eye(linear.n)  # each joint a double integrator in v: poles at -bandwidth
    elif settings.weights == "limits":
        Q, R = limit_weights(model, integral=False)
        if inertia is not None:
            R = inertia @ R @ inertia
    else:
        Q = settings.q_weight * np.eye(linear.A.shape[0])
        R = settings.r_weight * np.eye(linear.n)
    return OISMC(settings, model, linear, lqr_gain(linear.A, linear.B, Q, R, settings.period))


#: ``delta_o`` of the per-arm design over the disturbance bound it must dominate
SWITCHING_MARGIN = 1.2


def arm_design(model, timing: LoopTiming) -> dict:
    """On an arm other than the paper's: the law on accelerations (``input_scale="inertia"``,
    ``u = M(q) u_o - delta_o sat(s / phi) + V + G + F``) with the bandwidth weights and
    ``R_o = I`` (each joint's double pole at ``-bandwidth`` at the design pose), the nominal
    ``V + G`` (and ``F``), ``delta_o = 1.2 D`` (N m) for the stated disturbance bound ``D``,
    and, for the law's timing, the boundary layer
    :func:`~sim.controllers.arm_design.boundary_layer` with each joint's largest acceleration
    per unit torque ``max_q sum_j |M(q)^-1_ij|``, with the discrete Riccati equation at the
    control period of a sampled law.

    On accelerations ``F = (B_v^T B_v)^-1 B_v^T`` with ``B_v = B M(q*) = [0; I]``: the surface
    is in rad/s and ``ds/dt = M(q)^-1 (d - delta_o sat(s / phi))``, ISMC's with ``S = I``,
    hence ISMC's layer. On torques (``R_o = diag(M(q*))^-2``, the design at bdea34b)
    the coupled arms' LQR modes reached about 1,000 1/s, and under the lab profile Kinova's
    case I diverged at 5.3 s and SO-101's cases II and III diverged."""
    delta = SWITCHING_MARGIN * DISTURBANCE_BOUND
    phi = boundary_layer(timing, delta * np.ones(model.n), inverse_inertia_bounds(model))
    return {"weights": "bandwidth", "compensation": "gravity-coriolis", "compensated_design": True,
            "input_scale": "inertia", "delta": delta,
            "boundary_layer": tuple(float(f) for f in phi),
            "period": timing.riccati_period, **friction_design(model, timing)}


def tunable(settings: OISMCSettings) -> dict:
    """The uniform weights (eq. 32) or the arm's bandwidth, and the switching gain."""
    if settings.weights == "uniform":
        return {"q_weight": (-2.0, 2.0), "r_weight": (-2.0, 2.0), "delta": (-1.0, 1.0)}
    return {"bandwidth": (-0.5, 0.5), "delta": (-1.0, 1.0)}


SPEC = ControllerSpec(name="oismc", title="OISMC", settings=OISMCSettings, design=design_oismc,
                      tunable=tunable, arm_design=arm_design, color="tab:orange", order=1,
                      paper=True)

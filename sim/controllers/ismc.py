"""Integral sliding mode control (paper eqs. 10, 14, 15; Table 1).

With the tracking error ``e = q_r - q`` (eq. 9) and diagonal gains,

    s     = de/dt + alpha1 e + alpha2 int_0^t e dt - s_0                (eq. 10)
    u_eq  = M(q) [ddq_r + alpha1 de/dt + alpha2 e] + V(q, dq) + G(q)      (eq. 14)
    u     = u_eq + S delta sign(s)                                       (eq. 15)

where the model terms are evaluated at the nominal parameters (with the model's own joint
friction ``F(dq)`` added to ``u_eq`` where it has one, :mod:`sim.controllers.model_terms`). As printed,
``s_0 = 0`` (so ``s(0) = alpha1 e(0) != 0`` after a step) and ``S = I``; the
Lyapunov proof (eqs. 17-18) cancels ``M^-1`` against the switching term, which
holds only for ``S = M(q)``. Both readings are settings here
(``surface="zero-start"`` sets ``s_0 = s(0)``, ``switching_scale="inertia"``
sets ``S = M(q)``); docs/interpretation.md discusses them.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from sim.controllers.arm_design import (
    BANDWIDTH,
    DISTURBANCE_BOUND,
    LoopTiming,
    boundary_layer,
    friction_design,
    inverse_inertia_bounds,
)
from sim.controllers.base import ControllerSpec, ReferenceSample
from sim.controllers.design import check_boundary_layer, switching
from sim.controllers.gains import GainsMixin
from sim.controllers.model_terms import NominalDynamics, check_friction_band
from sim.core.checks import check_choice, check_positive
from sim.core.linearisation import LinearModel

__all__ = ["ISMCSettings", "ISMC", "design_ismc", "SPEC", "Surface", "SwitchingScale"]

Surface = Literal["paper", "zero-start"]
SwitchingScale = Literal["identity", "inertia"]


@dataclass(frozen=True)
class ISMCSettings:
    """ISMC gains (Table 1, same for every link) and readings of the paper.

    Attributes
    ----------
    alpha1, alpha2 : float
        Sliding-surface gains (1/s and 1/s^2), > 0.
    delta : float or tuple of float
        Switching gain (N m, or rad/s^2 when scaled by M), > 0: one for every joint, or one
        per joint.
    boundary_layer : float or tuple of float
        0 for ``sign(s)``; ``phi > 0`` (rad/s) replaces it by ``sat(s / phi)``: one for every
        joint, or one per joint.
    surface : {"paper", "zero-start"}
        ``"zero-start"`` subtracts ``s(0)`` so the motion starts on the surface.
    switching_scale : {"identity", "inertia"}
        Whether the switching torque is ``delta sign(s)`` or ``M(q) delta sign(s)``.
    friction_band : tuple of float or None
        rad per joint: the model's friction is compensated at the reference velocity, its
        Coulomb part saturated within the band (:mod:`sim.controllers.model_terms`); None (the
        default) at the measured rate. The per-arm designs set it
        (:func:`sim.controllers.arm_design.friction_bands`).
    """

    alpha1: float = 13.0
    alpha2: float = 13.0
    delta: float | tuple = 5.0
    boundary_layer: float | tuple = 0.0
    surface: Surface = "paper"
    switching_scale: SwitchingScale = "identity"
    friction_band: tuple | None = None

    def __post_init__(self):
        check_friction_band("ISMCSettings", self.friction_band)
        deltas = self.delta if isinstance(self.delta, tuple) else (self.delta,)
        check_positive("ISMCSettings", alpha1=self.alpha1, alpha2=self.alpha2,
                       **{f"delta[{i}]" if len(deltas) > 1 else "delta": d
                          for i, d in enumerate(deltas)})
        check_boundary_layer("ISMCSettings", self.boundary_layer)
        check_choice("ISMCSettings", "surface", self.surface, Surface)
        check_choice("ISMCSettings", "switching_scale", self.switching_scale, SwitchingScale)


class ISMC(GainsMixin):
    """ISMC law; states ``xi = [int e dt (n), s_0 (n)]``; gains ``alpha1, alpha2, delta`` (n, 1)."""

    name = "ismc"
    #: the nominal model terms the law's torque carries (:mod:`sim.controllers.model_terms`)
    model_terms = frozenset({"M", "V", "G", "F"})

    def __init__(self, settings: ISMCSettings, model):
        self.settings = settings
        self.n = model.n
        column = np.ones((model.n, 1))
        self.gains = {"alpha1": settings.alpha1 * column, "alpha2": settings.alpha2 * column,
                      "delta": _per_joint(settings.delta, model.n, "delta")}
        phi = _per_joint(settings.boundary_layer, model.n, "boundary_layer")
        if (phi > 0).all():
            self.gains["phi"] = phi
        self.n_states = 2 * model.n
        self._nominal = NominalDynamics(model, settings.friction_band)

    def _errors(self, x, ref: ReferenceSample):
        q, dq = x[: self.n], x[self.n:]
        return ref.q - q, ref.dq - dq

    def surface(self, x, xi, ref: ReferenceSample):
        """``s`` of eq. (10), shape (n, 1)."""
        e, de = self._errors(x, ref)
        return de + self.gain("alpha1") * e + self.gain("alpha2") * xi[: self.n] - xi[self.n:]

    def initial_state(self, x0, ref0: ReferenceSample):
        e, de = self._errors(x0, ref0)
        s0 = de + self.gain("alpha1") * e if self.settings.surface == "zero-start" else 0 * e
        return ca.vertcat(0 * e, s0)

    def output(self, x, xi, ref: ReferenceSample, switching_terms: bool = True):
        st = self.settings
        q, dq = x[: self.n], x[self.n:]
        e, de = self._errors(x, ref)
        M = self._nominal.inertia(q)
        a1, a2 = self.gain("alpha1"), self.gain("alpha2")
        u_eq = self._nominal.inverse_dynamics(q, dq, ref.ddq + a1 * de + a2 * e, ref, M)
        if not switching_terms:
            return u_eq
        sw = self.gain("delta") * switching(self.surface(x, xi, ref), self.optional_gain("phi"))
        if st.switching_scale == "inertia":
            sw = ca.mtimes(M, sw)
        return u_eq + sw

    def linear_output(self, x, xi, ref: ReferenceSample, inside_layer: bool = False):
        """What :mod:`sim.engine.stability` linearises: ``u_eq`` alone, since ``sign(s)`` has no
        derivative and ``sat(s / phi)`` is bounded (it cannot make a run blow up, only chatter);
        with ``inside_layer`` (and a boundary layer) ``u_eq + S (delta / phi) s``, the law
        inside the layer, whose stability says whether the loop can rest there as sampled."""
        return self.output(x, xi, ref, switching_terms=inside_layer and "phi" in self.gains)

    def integrand(self, x, xi, ref: ReferenceSample, u):
        e, _ = self._errors(x, ref)
        return ca.vertcat(e, ca.DM.zeros(self.n))


def _per_joint(value, n: int, name: str) -> np.ndarray:
    """A gain for every joint, or one per joint, as an (n, 1) column."""
    values = np.asarray(value, dtype=float).ravel()
    if values.size not in (1, n):
        raise ValueError(f"ISMCSettings.{name} holds {values.size} gains for {n} joints")
    return (values * np.ones(n)).reshape(n, 1)


def design_ismc(settings: ISMCSettings, model, linear: LinearModel) -> ISMC:
    """ISMC needs no linear design; ``linear`` is accepted for the common signature."""
    return ISMC(settings, model)


#: ``delta`` of the per-arm design over the torque disturbance bound it must dominate
SWITCHING_MARGIN = 1.2


def arm_design(model, timing: LoopTiming) -> dict:
    """On an arm other than the paper's: the surface from the bandwidth ``omega``
    (``alpha1 = 2 omega``, ``alpha2 = omega^2``: the nominal error's double pole at
    ``-omega``), a switching torque ``delta = 1.2 D`` per joint (N m) that dominates a torque
    disturbance ``|d_i| <= D`` (:data:`~sim.controllers.arm_design.DISTURBANCE_BOUND`), the
    motion starting on the surface (``surface="zero-start"``, the integral sliding mode's own
    idea), and, for the law's timing, the boundary layer
    :func:`~sim.controllers.arm_design.boundary_layer` with each joint's largest
    acceleration per unit torque, ``max_q sum_j |M(q)^-1_ij|``, in place of ``1/m``.

    The row sums, not ``1 / M_ii``: a torque on one joint accelerates the others through
    ``M^-1``, and on Kinova's light, coupled wrist (``M_44`` 9.7e-4 kg m^2, row sum 11,586
    1/(kg m^2)) a layer sized by ``M_44`` alone let the 1 kHz lab loop diverge in 21 ms of
    case III; the row sum bounds the sampled loop's gain by Gershgorin's theorem. Starting on
    the surface: as printed, ``s(0) = alpha1 e(0)`` (15.7 rad/s after a 0.785 rad step) must
    be driven to 0 by ``delta`` alone, about ``s(0) M_11 / delta`` = 19 s on UR5's first joint,
    during which the switching torque biases the error (UR5's steps settled in 8-9 s under the
    lab profile, against 0.6 s from the surface).

    With ``S = I`` and ``V = s^T M s / 2``, ``dV/dt = s^T (d - delta sign(s)) + s^T Mdot s / 2``
    (model terms cancelled by ``u_eq``): ``delta_i > D`` makes ``V`` decrease wherever the
    inertia's own change ``s^T Mdot s / 2`` is smaller than ``(delta - D) |s|_1``, i.e. near
    the surface. ``S = M(q)`` with ``delta_i`` in rad/s^2 instead needs ``delta_i >= D max_q
    sum_j |M^-1_ij|``, whose torque ``M delta`` reached 350 N m on Panda's first joint (its
    drive gives 87): that design chattered the drives into saturation under the lab profile.
    """
    delta = SWITCHING_MARGIN * DISTURBANCE_BOUND * np.ones(model.n)
    phi = boundary_layer(timing, delta, inverse_inertia_bounds(model))
    return {"alpha1": 2 * BANDWIDTH, "alpha2": BANDWIDTH ** 2, "switching_scale": "identity",
            "surface": "zero-start",
            "delta": tuple(float(d) for d in delta),
            "boundary_layer": tuple(float(f) for f in phi), **friction_design(model, timing)}


def tunable(settings: ISMCSettings) -> dict:
    """The surface's slopes and the switching gain (all joints' together)."""
    return {"alpha1": (-0.5, 0.5), "alpha2": (-1.0, 1.0), "delta": (-1.0, 1.0)}


SPEC = ControllerSpec(name="ismc", title="ISMC", settings=ISMCSettings, design=design_ismc,
                      tunable=tunable, arm_design=arm_design, color="tab:blue", order=0,
                      paper=True)

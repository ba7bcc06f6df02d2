"""LQR with integral action, LQRT (paper eqs. 19-22).

On the linear model (7)-(8), augmented with ``x_e = int_0^t (r - C x) dt``,

    d/dt [x; x_e] = [[A, 0], [-C, 0]] [x; x_e] + [[B], [-D]] u + [[0], [I]] r   (eq. 20)
    u = -K [x; x_e],   K = R^-1 B~^T P,  P from the Riccati equation (21)   (eq. 22)

with ``Q = I6`` and ``R = 0.01 I2`` (eq. 31). As printed, the feedback acts on
the state ``x`` itself, not on ``x - x_r``, and there is no gravity feedforward:
the integral states alone carry the load, which is why LQRT is slow.

On another arm the design is stated in its own terms (:mod:`sim.controllers.arm_design`):
``weights="bandwidth"`` puts the closed loop's poles near ``-bandwidth`` whatever the
inertia, ``weights="limits"`` takes Bryson's rule from the URDF's limits, and
``about="operating-point"`` acts about the design pose ``x* = [q*, 0]`` with the
nominal gravity (and the model's own joint friction ``F``, :mod:`sim.controllers.model_terms`) as
feedforward, designed on the plant that feedforward leaves
(:func:`~sim.controllers.arm_design.gravity_compensated`):

    u = G(q) + F(dq) - K [x - x*; x_e]

and ``about="reference"`` (the per-arm default) feeds back the state error instead, the
usual servo form of LQR with integral action, with the same feedforward and design:

    u = G(q) + F(dq) - K [x - x_r; x_e],   x_r = [q_r; dq_r]

It differs from the operating-point form only while the reference moves away from
``q*``: a joint that follows a sine is then driven by its error rather than pulled back to
``q*`` and left to the integral (which, on UR5's case III, kept the stepped joint from
settling within 10 s).

The per-arm design acts on accelerations (``input_scale="inertia"``: ``M(q) K [...]``, with
the nominal ``V(q, dq)`` added to the feedforward, so that the arm is the chain of
integrators the gain was designed for; without ``V`` the centrifugal push of the arm's sines
on Panda's finger, a 15 g prismatic joint, kept it from settling in case III) and,
where the URDF gives effort limits, keeps the command within them by scaling the whole
feedback, ``u = G + F - alpha M(q) K [...]`` with the largest ``alpha <= 1`` that does
(:meth:`LQRT.feedback_scale`), integrating no joint meanwhile.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from sim.controllers.arm_design import (
    BANDWIDTH,
    LoopTiming,
    bandwidth_weights,
    friction_design,
    gravity_compensated,
    limit_weights,
)
from sim.controllers.base import ControllerSpec, ReferenceSample
from sim.controllers.design import augment_with_integrator, lqr_gain
from sim.controllers.gains import GainsMixin
from sim.controllers.model_terms import NominalDynamics, check_friction_band
from sim.core.checks import check_choice, check_nonnegative, check_positive
from sim.core.linearisation import LinearModel

__all__ = ["LQRTSettings", "LQRT", "design_lqrt", "SPEC"]


Weights = Literal["uniform", "bandwidth", "limits"]
About = Literal["origin", "operating-point", "reference"]
InputScale = Literal["none", "inertia"]


@dataclass(frozen=True)
class LQRTSettings:
    """LQRT weights: ``Q = q_weight I_{3n}``, ``R = r_weight I_n`` (eq. 31, ``"uniform"``),
    or the arm's bandwidth or limit weights; the point the law acts about.

    Attributes
    ----------
    q_weight, r_weight : float
        The uniform weights (eq. 31), > 0.
    weights : {"uniform", "bandwidth", "limits"}
    bandwidth : float
        rad/s, > 0: the triple pole of each joint's loop with ``weights="bandwidth"``.
    about : {"origin", "operating-point"}
        ``u = -K [x; x_e]`` as printed, or ``u = G(q) + F(dq) - K [x - x*; x_e]``.
    friction_band : tuple of float or None
        rad per joint: the model's friction is compensated at the reference velocity, its
        Coulomb part saturated within the band (:mod:`sim.controllers.model_terms`); None (the
        default) at the measured rate. The per-arm designs set it
        (:func:`sim.controllers.arm_design.friction_bands`).
    """

    q_weight: float = 1.0
    r_weight: float = 0.01
    weights: Weights = "uniform"
    bandwidth: float = BANDWIDTH
    about: About = "origin"
    period: float = 0.0
    input_scale: InputScale = "none"
    effort_limit: bool = False
    friction_band: tuple | None = None

    def __post_init__(self):
        check_friction_band("LQRTSettings", self.friction_band)
        check_positive("LQRTSettings", q_weight=self.q_weight, r_weight=self.r_weight,
                       bandwidth=self.bandwidth)
        check_nonnegative("LQRTSettings", period=self.period)
        check_choice("LQRTSettings", "weights", self.weights, Weights)
        check_choice("LQRTSettings", "about", self.about, About)
        check_choice("LQRTSettings", "input_scale", self.input_scale, InputScale)
        if (self.input_scale == "inertia" or self.effort_limit) and self.about == "origin":
            raise ValueError("LQRTSettings.input_scale = 'inertia' and effort_limit need about = "
                             "'operating-point' or 'reference' (the law then uses the model)")


class LQRT(GainsMixin):
    """LQRT law ``u = -K_x x - K_e x_e``; state ``xi = x_e`` (rad s); gain ``K = [K_x | K_e]`` (n, 3n)."""

    name = "lqrt"

    def __init__(self, gain: np.ndarray, n: int, x_op=None, model=None, about: About = "origin",
                 input_scale: InputScale = "none", effort_limit=None, friction_band=None):
        self.gains = {"K": np.asarray(gain, dtype=float)}
        self.n = n
        self.n_states = n
        self.about, self.input_scale = about, input_scale
        #: (n,) N m, the drives' effort limits the integrator respects, or None
        self.effort_limit = None if effort_limit is None else np.asarray(effort_limit, float)
        self._x_op = None if x_op is None else ca.DM(np.asarray(x_op, dtype=float))
        self._nominal = None if model is None else NominalDynamics(model, friction_band)

    @property
    def model_terms(self) -> frozenset:
        """The nominal model terms the law's torque carries (:mod:`sim.controllers.model_terms`):
        ``G + F`` about the operating point or the reference (and ``V`` on accelerations),
        none as printed."""
        if self._x_op is None:
            return frozenset()
        return frozenset({"V", "G", "F"} if self.input_scale == "inertia" else {"G", "F"})

    def initial_state(self, x0, ref0: ReferenceSample):
        return ca.DM.zeros(self.n)

    def _terms(self, x, xi, ref: ReferenceSample):
        """``(G + F, M(q) K [x - x_r; x_e])`` (each (n, 1), N m; ``G + F + V`` and ``M(q)``
        with the inertia scale, else ``K [...]`` alone), the law being ``u = G + F (+ V) -
        alpha M K [...]``."""
        q, dq = x[: self.n], x[self.n:]
        load = self._nominal.gravity(q)
        if self.input_scale == "inertia":  # on accelerations: the arm's own V cancelled too
            load = load + self._nominal.coriolis(q, dq)
        feedforward = self._nominal.with_friction(load, q, dq, ref)
        about = ref.x if self.about == "reference" else self._x_op
        feedback = ca.mtimes(self.gain("K"), ca.vertcat(x - about, xi))
        if self.input_scale == "inertia":
            feedback = ca.mtimes(self._nominal.inertia(x[: self.n]), feedback)
        return feedforward, feedback

    def feedback_scale(self, feedforward, feedback):
        """``alpha`` in [0, 1]: 1 while every joint's torque is within its drive's effort
        limit ``L``, else the largest factor of the feedback that keeps all of them within it,

            alpha = max(0, min(1, min_i (L_i + sign(f_i) g_i) / |f_i|)),

        with ``g = G + F`` and ``f`` the feedback torque (so that ``|g_i - alpha f_i| <= L_i``
        wherever ``|g_i| <= L_i``). Scaling the whole feedback keeps its direction: clipped
        joint by joint, the drives turn a coupled arm's command (the acceleration ``K [...]``
        it was designed for) into another, and on Panda with its finger the lab profile's
        case I, every joint saturated after its 0.785 rad step, diverged at 1.16 s."""
        limit = ca.DM(self.effort_limit)
        room = (limit + ca.sign(feedback) * feedforward) / ca.fmax(ca.fabs(feedback), 1e-300)
        return ca.fmax(0, ca.fmin(1, ca.mmin(room)))

    def output(self, x, xi, ref: ReferenceSample):
        if self._x_op is None:
            return -ca.mtimes(self.gain("K"), ca.vertcat(x, xi))
        feedforward, feedback = self._terms(x, xi, ref)
        if self.effort_limit is not None:
            feedback = self.feedback_scale(feedforward, feedback) * feedback
        return feedforward - feedback

    #: what :mod:`sim.engine.stability` says of :meth:`linear_output`
    linear_note = "linearised with its feedback unscaled (alpha = 1: within the drives' limits)"

    def linear_output(self, x, xi, ref: ReferenceSample, **options):
        """What :mod:`sim.engine.stability` linearises: the law with ``alpha = 1``
        (:meth:`feedback_scale`, whose ``sign`` of the feedback has no derivative where the
        feedback vanishes; at an operating point within the drives' limits ``alpha`` is 1
        about it)."""
        if self._x_op is None:
            return self.output(x, xi, ref)
        feedforward, feedback = self._terms(x, xi, ref)
        return feedforward - feedback

    def integrand(self, x, xi, ref: ReferenceSample, u):
        if self.effort_limit is None:
            return ref.q - x[: self.n]
        # conditional integration: while the feedback is scaled down to the drives' limits
        # (some joint's command then sits at its limit) or a command exceeds a limit, no joint
        # winds up; read from u itself, so that the model terms are not evaluated twice a step
        # (the margin keeps a command rounded to just inside its limit from counting as free)
        limit = ca.DM(self.effort_limit * (1 - 1e-9))
        free = ca.mmax(ca.fabs(u) - limit) < 0
        return ca.if_else(free, ref.q - x[: self.n], ca.DM.zeros(self.n))


def design_lqrt(settings: LQRTSettings, model, linear: LinearModel) -> LQRT:
    """Gain from ``control.lqr`` on the augmented model (eqs. 20-22)."""
    if settings.about != "origin":
        linear = dataclasses.replace(linear, A=gravity_compensated(model, linear))
    inertia = model.M(linear.q_op) if settings.input_scale == "inertia" else None
    if inertia is not None:  # the gain acts on accelerations: u = M(q*) v at the design pose
        linear = dataclasses.replace(linear, B=linear.B @ inertia, D=linear.D @ inertia)
    A_aug, B_aug = augment_with_integrator(linear)
    if settings.weights == "bandwidth":
        Q, R = bandwidth_weights(model, linear.q_op, settings.bandwidth, integral=True)
        if inertia is not None:
            R = np.eye(linear.n)  # each joint a triple integrator in v: poles at -bandwidth
    elif settings.weights == "limits":
        Q, R = limit_weights(model, integral=True)
        if inertia is not None:
            R = inertia @ R @ inertia
    else:
        Q = settings.q_weight * np.eye(A_aug.shape[0])
        R = settings.r_weight * np.eye(linear.n)
    gain = lqr_gain(A_aug, B_aug, Q, (R + R.T) / 2, settings.period)
    if settings.about == "origin":
        return LQRT(gain, linear.n)
    limit = np.asarray(model.limits.effort, dtype=float) if settings.effort_limit else None
    return LQRT(gain, linear.n, np.concatenate([linear.q_op, np.zeros(linear.n)]), model,
                settings.about, settings.input_scale, limit, settings.friction_band)


def arm_design(model, timing: LoopTiming) -> dict:
    """On an arm other than the paper's: bandwidth weights, designed about the design pose,
    acting on the state error (``about="reference"``), with the discrete Riccati equation at
    the control period of a sampled law (``timing.riccati_period``)."""
    return {"weights": "bandwidth", "about": "reference", "period": timing.riccati_period,
            "input_scale": "inertia",
            "effort_limit": bool(np.isfinite(np.asarray(model.limits.effort, float)).any()),
            **friction_design(model, timing)}


def tunable(settings: LQRTSettings) -> dict:
    """The weights that shape the design: the uniform ``Q`` and ``R`` (eq. 31) within a
    factor of 100, or the bandwidth of the arm's weights within a factor of about 3."""
    if settings.weights == "uniform":
        return {"q_weight": (-2.0, 2.0), "r_weight": (-2.0, 2.0)}
    return {"bandwidth": (-0.5, 0.5)} if settings.weights == "bandwidth" else {}


SPEC = ControllerSpec(name="lqrt", title="LQRT", settings=LQRTSettings, design=design_lqrt,
                      tunable=tunable, arm_design=arm_design, color="tab:green", order=2,
                      paper=True)

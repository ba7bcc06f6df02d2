"""Super-twisting sliding mode control through the nominal inverse dynamics.

With the tracking error ``e = q_r - q``, per joint the sliding variable

    s = de/dt + Lambda e,

and the nominal model's ``M(q)``, ``V(q, dq) = C(q, dq) dq`` and ``G(q)``
(:mod:`sim.core.model`),

    tau   = M(q) [ddq_r + Lambda de/dt + k1 |s|^(1/2) sign(s) + w] + V(q, dq) + G(q) + F(dq),
    dw/dt = k2 sign(s),

with ``w`` (n, rad/s^2) the law's own state, ``w(0) = 0``, and ``F`` the model's own joint
friction where it has one (:mod:`sim.controllers.model_terms`). The control is continuous: the
discontinuity sits under the integral (Levant 1993). On a plant
``M ddq + V + G + F = tau + tau_d``, with ``tau_d`` whatever the model lacks (a disturbance,
friction, parameter error) and ``rho = M(q)^-1 tau_d`` (rad/s^2), the sliding variable obeys

    ds/dt = -k1 |s|^(1/2) sign(s) + z,   dz/dt = -k2 sign(s) - d rho/dt,   z = -(w + rho),

the super-twisting algorithm with a perturbation of rate ``|d rho/dt| <= L``. For gains
large enough against ``L``, ``s`` and ``z`` reach 0 in finite time (Levant 1993; a strict
quadratic Lyapunov function and a bound of that time in Moreno & Osorio 2012) and stay
there: ``w = -rho`` cancels the perturbation and, on ``s = 0``, each error decays as
``exp(-Lambda t)``. ``k2 > L`` is necessary (``w`` must outrun the perturbation); the
gains here are Levant's (2003) choice for this algorithm (the first-order robust exact
differentiator, lambda_1 = 1.5, lambda_0 = 1.1):

    k1_i = 1.5 sqrt(L_i),   k2_i = 1.1 L_i,   L_i = D max_q sum_j |M(q)^-1_ij|,

per joint ``i``, where ``D`` bounds each joint's disturbance rate, ``|d tau_d,j/dt| <= D``, so
that ``|d rho_i/dt| <= sum_j |M^-1_ij| |d tau_d,j/dt| <= L_i``. The bound covers the
disturbance's own rate, not the part ``(d M^-1/dt) tau_d`` from the inertia changing along
the motion. (A bound common to all joints, ``sqrt(n) D / lambda_min(M)``, is never smaller
than any ``L_i`` and is far larger for the heavy joints of an arm whose wrist is light:
on Panda 3,000 against ``L_1 = 336`` rad/s^3; there the heavy joints' larger gains saturated
the drives under the 1 kHz lab profile until the run diverged.) The older closed-form sufficient condition ``k1^2 >= 4 L (k2 + L) / (k2 - L)``
(Levant 1998) is more conservative than Levant's choice (with ``k2 = 1.1 L`` it asks for
``k1 >= 9.2 sqrt(L)``); ``k1_factor`` raises ``k1`` to meet it.

The row sums (and ``lambda_min``, ``lambda_max`` of ``M``, reported) come from sampling ``M`` over the box of joint ranges
given by the model's joint limits (:class:`sim.core.model.JointLimits`); a joint whose
limit, lower or upper, is missing (every joint of the planar arms) is taken over
``[-pi, pi]`` (rad, or m for a prismatic joint), which for a revolute joint is every
angle. The sample is the box's centre, its corners (when there are at most as many as the
random points) and :data:`INERTIA_SAMPLES` points drawn uniformly with the fixed seed
:data:`INERTIA_SEED`, so the design is reproducible; a sample can miss the true minimum
between points, by little for the smooth ``M`` of an arm.

**Sampled, and the boundary layer.** Evaluated every ``T`` seconds and acting ``lag`` late
(``tau = T + lag``), the law's ``k1 |s|^(1/2) sign(s)`` cannot keep ``s`` at 0: its gain
``k1 / (2 |s|^(1/2))`` grows without bound as ``s`` shrinks, and where it passes about
``1 / (2 tau)``, at ``|s| ~ k1^2 tau^2``, the sampled loop chatters (Levant's sampled accuracy,
``|s| = O(L tau^2)``). With ``loop_delay = tau > 0`` the twisting is linear inside the layer

    phi_i = (2 k1_i tau)^2   (rad/s),

where that gain is ``1 / (2 tau)``, the rule the per-arm ISMC and OISMC layers follow
(:func:`sim.controllers.arm_design.boundary_layer`):

    k1 |s|^(1/2) sign(s)  ->  k1 max(|s|, phi)^(1/2) sat(s / phi),
    k2 sign(s)            ->  k2 sat(s / phi),

both continuous at ``|s| = phi`` and equal to the law above outside it. Inside, ``s`` obeys
the linear ``ds/dt = -s / (2 tau) + z``, ``dz/dt = -k2 s / phi`` (a PI on ``s``; with
``k2 = 1.1 L`` and ``k1 = 1.5 sqrt(L)``, ``k2 / phi = 0.12 / tau^2`` whatever ``L``: damping
ratio 0.71 at ``0.35 / tau``), which a constant ``rho`` leaves at ``s = 0`` but which trades
the finite-time convergence for an exponential one inside the layer. On Kinova under
``profiles/lab_any_arm.toml`` (``tau`` = 2.8 ms, the wrist's ``L = 58,000 rad/s^3``) the law
without the layer left joints 4 and 6 chattering within +-11 mrad after 5 s of case I; the
per-arm design (:func:`arm_design`) sets ``loop_delay`` from the law's loop timing.

The law knows nothing of an actuator's torque limit: while the torque saturates, ``s``
stays away from 0 and ``w`` integrates on (windup), which a tight limit (a hardware
profile's ``[actuator]``) turns into large overshoots.

References: A. Levant, "Sliding order and sliding accuracy in sliding mode control",
Int. J. Control 58(6), 1993; A. Levant, "Robust exact differentiation via sliding mode
technique", Automatica 34(3), 1998; A. Levant, "Higher-order sliding modes,
differentiation and output-feedback control", Int. J. Control 76(9-10), 2003;
J. A. Moreno, M. Osorio, "Strict Lyapunov functions for the super-twisting algorithm",
IEEE Trans. Automatic Control 57(4), 2012.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from sim.controllers.arm_design import (
    LoopTiming,
    friction_design,
    inertia_bounds,
    inverse_inertia_bounds,
)
from sim.controllers.base import ControllerSpec, ReferenceSample
from sim.controllers.design import switching as sign_or_sat
from sim.controllers.gains import GainsMixin
from sim.controllers.model_terms import NominalDynamics, check_friction_band
from sim.core.checks import check_nonnegative, check_positive
from sim.core.linearisation import LinearModel

__all__ = ["SuperTwistingSettings", "SuperTwisting", "design_super_twisting", "arm_design",
           "SPEC"]

@dataclass(frozen=True)
class SuperTwistingSettings:
    """Surface slope and the disturbance bound the gains are designed for.

    The default ``Lambda = 10 1/s`` is computed torque's bandwidth: on the surface each error
    decays as ``exp(-10 t)`` (2 % in 0.4 s, near ISMC's alpha1 = 13 1/s). The default
    ``D = 5 N m/s`` per joint is the largest rate of the robustness study's sinusoidal torque
    disturbance (1 N m at 5 rad/s, :mod:`sim.studies.common.perturbations`). Its steps have no
    bounded rate, but a step only restarts the convergence: ``w`` then settles at the new
    ``-rho``.

    Attributes
    ----------
    bandwidth : float
        Surface slope ``Lambda`` (1/s), > 0.
    disturbance_rate : float
        ``D``, bound of each joint's torque disturbance rate ``|d tau_d,i/dt|`` (N m/s, or
        N/s for a prismatic joint), > 0.
    k1_factor : float
        ``k1 = k1_factor sqrt(L)``, > 0 (Levant 2003: 1.5).
    k2_factor : float
        ``k2 = k2_factor L``, > 1 (Levant 2003: 1.1; ``k2 > L`` is necessary).
    friction_band : tuple of float or None
        rad per joint: the model's friction is compensated at the reference velocity, its
        Coulomb part saturated within the band (:mod:`sim.controllers.model_terms`); None (the
        default) at the measured rate. The per-arm designs set it
        (:func:`sim.controllers.arm_design.friction_bands`).
    loop_delay : float
        ``tau`` (s), >= 0: the delay of the loop the law runs in (its period plus its lag),
        for which the twisting is linear inside the layer ``phi_i = (2 k1_i tau)^2`` (module
        docstring); 0 (the default) is Levant's law as written. The per-arm design sets it.
    """

    bandwidth: float = 10.0
    disturbance_rate: float = 5.0
    k1_factor: float = 1.5
    k2_factor: float = 1.1
    friction_band: tuple | None = None
    loop_delay: float = 0.0

    def __post_init__(self):
        check_friction_band("SuperTwistingSettings", self.friction_band)
        check_positive("SuperTwistingSettings", bandwidth=self.bandwidth,
                       disturbance_rate=self.disturbance_rate, k1_factor=self.k1_factor,
                       k2_factor=self.k2_factor)
        check_nonnegative("SuperTwistingSettings", loop_delay=self.loop_delay)
        if self.k2_factor <= 1:
            raise ValueError(f"SuperTwistingSettings.k2_factor = {self.k2_factor!r} must be > 1 "
                             "(k2 > L is necessary)")


class SuperTwisting(GainsMixin):
    """Super-twisting law; states ``xi = w`` (n, rad/s^2); gains ``lam`` (1/s), ``k1``
    (rad^1/2 s^-3/2) and ``k2`` (rad/s^3), (n, 1) each.

    Attributes
    ----------
    inertia_range : tuple of float
        ``(lambda_min, lambda_max)`` of M(q) over the joint ranges (kg m^2).
    rate_bound : ndarray
        ``L_i`` (rad/s^3, shape (n,)) the gains of each joint are designed for.

    With ``loop_delay > 0`` the gains hold ``phi`` (rad/s, (n, 1)) too, the boundary layer.
    """

    name = "super_twisting"
    #: the nominal model terms the law's torque carries (:mod:`sim.controllers.model_terms`)
    model_terms = frozenset({"M", "V", "G", "F"})

    def __init__(self, settings: SuperTwistingSettings, model,
                 inertia_range: tuple[float, float], inverse_row_sums: np.ndarray):
        self.settings = settings
        self.n = model.n
        self.n_states = model.n
        self.inertia_range = inertia_range
        self.rate_bound = settings.disturbance_rate * np.asarray(inverse_row_sums, dtype=float)
        L = self.rate_bound.reshape(model.n, 1)
        self.gains = {"lam": settings.bandwidth * np.ones((model.n, 1)),
                      "k1": settings.k1_factor * np.sqrt(L),
                      "k2": settings.k2_factor * L}
        if settings.loop_delay > 0:
            self.gains["phi"] = (2 * settings.loop_delay * self.gains["k1"]) ** 2
        self._nominal = NominalDynamics(model, settings.friction_band)

    def _errors(self, x, ref: ReferenceSample):
        q, dq = x[: self.n], x[self.n:]
        return ref.q - q, ref.dq - dq

    def surface(self, x, ref: ReferenceSample):
        """``s = de/dt + Lambda e`` (rad/s), shape (n, 1)."""
        e, de = self._errors(x, ref)
        return de + self.gain("lam") * e

    def initial_state(self, x0, ref0: ReferenceSample):
        return ca.DM.zeros(self.n)

    def _twisting(self, s):
        """``k1 |s|^(1/2) sign(s)``, or with the layer ``k1 max(|s|, phi)^(1/2) sat(s/phi)``."""
        phi = self.optional_gain("phi")
        if phi is None:
            return self.gain("k1") * ca.sqrt(ca.fabs(s)) * ca.sign(s)
        return self.gain("k1") * ca.sqrt(ca.fmax(ca.fabs(s), phi)) * sign_or_sat(s, phi)

    def output(self, x, xi, ref: ReferenceSample, switching: bool = True):
        q, dq = x[: self.n], x[self.n:]
        _, de = self._errors(x, ref)
        twisting = self._twisting(self.surface(x, ref)) + xi if switching else xi
        acceleration = ref.ddq + self.gain("lam") * de + twisting
        return self._nominal.inverse_dynamics(q, dq, acceleration, ref)

    @property
    def linear_note(self) -> str:
        """What :mod:`sim.engine.stability` says of :meth:`linear_output`."""
        if "phi" in self.gains:
            return "linearised inside its boundary layer (the twisting as k1 s / phi^(1/2))"
        return "linearised without its switching terms (linear_output)"

    def linear_output(self, x, xi, ref: ReferenceSample, **options):
        """What :mod:`sim.engine.stability` linearises: the law without
        ``k1 |s|^(1/2) sign(s)``, which has no derivative on the surface, or with a boundary
        layer the whole law (linear inside it)."""
        return self.output(x, xi, ref, switching="phi" in self.gains)

    def integrand(self, x, xi, ref: ReferenceSample, u):
        return self.gain("k2") * sign_or_sat(self.surface(x, ref), self.optional_gain("phi"))


def design_super_twisting(settings: SuperTwistingSettings, model,
                          linear: LinearModel) -> SuperTwisting:
    """Gains from ``D`` and the sampled row sums of ``M^-1`` (module docstring); ``linear``
    is accepted for the common signature."""
    return SuperTwisting(settings, model, inertia_bounds(model), inverse_inertia_bounds(model))


def arm_design(model, timing: LoopTiming) -> dict:
    """On an arm other than the paper's: the boundary layer for the law's loop timing,
    ``loop_delay = T + lag`` (module docstring), and the friction compensation
    (:func:`~sim.controllers.arm_design.friction_design`); the gains stay Levant's from the
    row sums."""
    return {"loop_delay": timing.period + timing.lag, **friction_design(model, timing)}


def tunable(settings: SuperTwistingSettings) -> dict:
    """The surface slope within a factor of about 3, the disturbance rate the gains are
    designed for within a factor of 10."""
    return {"bandwidth": (-0.5, 0.5), "disturbance_rate": (-1.0, 1.0)}


SPEC = ControllerSpec(name="super_twisting", title="Super-twisting",
                      settings=SuperTwistingSettings, design=design_super_twisting,
                      tunable=tunable, arm_design=arm_design, color="tab:brown",
                      order=4)

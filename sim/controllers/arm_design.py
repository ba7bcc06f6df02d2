"""Designs in the arm's own terms: joint ranges, inertia bounds, bandwidth and limit weights.

A law's default design on an arm other than the paper's (its ``SPEC.arm_design``) is stated
through these, so that it fits the arm whatever its size:

- the **design pose** ``q*``: the centre of each joint's range (0 where a joint has no
  limits), where the linear design model is taken and the default scenarios start;
- **bandwidth weights** for LQR-type laws: with ``tau_i = M_ii(q*) v_i`` each joint is,
  about ``q*`` and without its coupling, a double integrator in the acceleration ``v_i``;
  weighting ``v`` (``R = diag(M(q*))^-2``) and the state by powers of a bandwidth ``omega``
  puts each joint's poles near ``-omega`` whatever its inertia:

      state [q, dq]:        Q = diag(omega^4 I, 2 omega^2 I)        (double pole at -omega)
      state [q, dq, x_e]:   Q = diag(3 omega^4 I, 3 omega^2 I, omega^6 I)   (triple pole)

  Only the diagonal of M is weighted: with the full ``R = M(q*)^-2`` a constant gain leans on
  the coupling of joints whose axes are nearly parallel at ``q*`` (Panda's 1 and 3); at commit
  653e12b ``armctl compare --model <panda> --duration 3 --controller oismc lqrt`` overshot by
  288 % and 387 % on joint 1, against 1.2 % and 1.0 % with the diagonal, and OISMC's case I
  still left four joints unsettled after 10 s with it (this session). The price of the
  diagonal is fast modes on coupled arms (near 1,100 1/s on Panda, which a 1 kHz loop cannot
  hold, hence the discrete Riccati design there). The per-arm LQRT and OISMC avoid both by acting on
  accelerations through ``M(q)`` at every state (``input_scale="inertia"``, R = I in ``v``);

- **limit weights** (Bryson's rule): ``Q`` the inverse squares of the largest acceptable
  excursion of each state, ``R`` of each joint's effort limit, from the URDF's position,
  velocity and effort limits with the fallbacks :data:`FALLBACKS` where a limit is missing;
- **inertia bounds** of ``M(q)`` over the joint ranges (sampled: the box's centre, corners and
  :data:`INERTIA_SAMPLES` seeded random points), which scale switching gains to the stated
  torque-disturbance bound;
- the **friction band** of the laws' friction compensation (:func:`friction_bands`), on arms
  whose URDF has joint friction;
- the **loop timing** (:class:`LoopTiming`): how often the law is evaluated and how late its
  torque acts. A switching term ``delta sign(s)`` evaluated every ``T`` seconds moves ``s`` by
  about ``delta T a`` per period (``a`` the joint's acceleration per unit torque, at most
  ``max_q sum_j |M(q)^-1_ij|``) whatever its sign requests; where that band is wide the
  per-arm designs make the switching linear inside a boundary layer ``phi``, whose gain
  ``g = delta a / phi`` (1/s) the sampled loop holds: with the torque acting ``lag`` after
  the measurement, ``s_(k+1) = s_k - g T s_(k-d)`` (``d = lag / T``) is stable for about
  ``g (T + lag) < 1``, and :func:`boundary_layer` takes half that,
  ``phi = 2 (T + lag) delta a``.

Where a joint has no position limit its range is taken as ``[-pi, pi]`` (rad) for sampling
and its design pose as 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.core.scenarios import BANDWIDTH

__all__ = ["LoopTiming", "boundary_layer", "joint_ranges", "inertia_bounds",
           "inverse_inertia_bounds", "gravity_compensated", "bandwidth_weights", "limit_weights",
           "friction_bands", "friction_design", "FRICTION_PHASE", "FRICTION_DAMPING",
           "INERTIA_SAMPLES", "INERTIA_SEED", "FALLBACKS", "DISTURBANCE_BOUND", "BANDWIDTH"]

#: The torque disturbance (N m per joint) switching gains are designed to dominate by
#: default: the robustness study's step (2 N m) plus sine (1 N m) bounds.
DISTURBANCE_BOUND = 3.0
#: Bryson's rule where a URDF gives no limit: half a range (rad), a velocity (rad/s), an
#: effort (N m), and the time over which the integral of the error is weighed (s).
FALLBACKS = {"half_range": math.pi, "velocity": 2.0, "effort": 10.0, "integral_time": 1.0}


#: The phase (rad) the loop's lag may cost at the crossover of the Coulomb compensation's
#: stiffness (:func:`friction_bands`).
FRICTION_PHASE = 0.3


#: The damping ratio the Coulomb compensation's stiffness leaves a joint at least
#: (:func:`friction_bands`).
FRICTION_DAMPING = 0.5


#: Random joint configurations at which M(q) is evaluated (besides the box's centre, corners).
INERTIA_SAMPLES = 4096


#: Seed of those configurations.
INERTIA_SEED = 0


@dataclass(frozen=True)
class LoopTiming:
    """When a law acts: evaluated every ``period`` s (a sampled controller's period, or the
    engine's step ``dt`` for the continuous law), its torque applied ``lag`` s after the
    measurement it was computed from (the delay line plus the rate filter's time constant).

    Attributes
    ----------
    period : float
        s, > 0.
    lag : float
        s, >= 0.
    sampled : bool
        Whether the law runs as a sampled-data controller (a hardware profile's), for which
        the LQR-type per-arm designs solve the discrete Riccati equation at ``period``.
    """

    period: float
    lag: float = 0.0
    sampled: bool = False

    @property
    def riccati_period(self) -> float:
        """The period of the discrete Riccati design: ``period`` if sampled, else 0
        (the continuous Riccati equation)."""
        return self.period if self.sampled else 0.0

    def __post_init__(self):
        if not (math.isfinite(self.period) and self.period > 0):
            raise ValueError(f"LoopTiming.period = {self.period!r} s must be finite and > 0")
        if not (math.isfinite(self.lag) and self.lag >= 0):
            raise ValueError(f"LoopTiming.lag = {self.lag!r} s must be finite and >= 0")


def boundary_layer(timing: LoopTiming, gain, acceleration) -> np.ndarray:
    """``phi_i = 2 (T + lag) delta_i a_i`` per joint (module docstring): the layer inside
    which the switching's linear gain ``delta_i a_i / phi_i`` is half what a loop sampled
    every ``T`` and acting ``lag`` late holds; ``gain`` is ``delta`` (N m) and
    ``acceleration`` ``a`` the joint's acceleration per unit torque (1/(kg m^2); 1 for a
    switching already in acceleration units)."""
    return 2.0 * (timing.period + timing.lag) * np.asarray(gain, float) * np.asarray(
        acceleration, float)


def joint_ranges(model) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """``(lower, upper, assumed)``: each joint's position range from the model's limits, or
    ``[-pi, pi]`` for a joint that lacks either limit; ``assumed`` lists those joints
    (0-based)."""
    limits = model.limits
    lower, upper = np.array(limits.lower, dtype=float), np.array(limits.upper, dtype=float)
    missing = ~(np.isfinite(lower) & np.isfinite(upper))
    lower[missing], upper[missing] = -math.pi, math.pi
    return lower, upper, np.flatnonzero(missing).tolist()


def inertia_bounds(model, samples: int = INERTIA_SAMPLES,
                   seed: int = INERTIA_SEED) -> tuple[float, float]:
    """``(lambda_min, lambda_max)``: the extreme eigenvalues of ``M(q)`` (kg m^2) over the
    sampled configurations (module docstring), at ``model.p``."""
    Q = _sampled_configurations(model, samples, seed)
    n = model.n
    blocks = np.asarray(model.functions["M"].map(Q.shape[1])(Q, model.p))  # [M(q_1), M(q_2), ..]
    eigenvalues = np.linalg.eigvalsh(blocks.reshape(n, Q.shape[1], n).transpose(1, 0, 2))
    lo, hi = float(eigenvalues.min()), float(eigenvalues.max())
    if not (math.isfinite(lo) and lo > 0):
        raise ValueError(f"M(q) of {model.name} is not positive definite over the joint ranges "
                         f"(smallest sampled eigenvalue {lo!r})")
    return lo, hi


def _sampled_configurations(model, samples: int = INERTIA_SAMPLES,
                            seed: int = INERTIA_SEED) -> np.ndarray:
    """(n, K) joint configurations: the box of :func:`joint_ranges`' centre, its corners
    (when there are at most ``samples`` of them) and ``samples`` seeded uniform points."""
    lower, upper, _ = joint_ranges(model)
    n = model.n
    points = [(lower + upper) / 2]
    if 2 ** n <= samples:
        corners = np.array(np.meshgrid(*[[0.0, 1.0]] * n, indexing="ij")).reshape(n, -1).T
        points += list(lower + corners * (upper - lower))
    points += list(np.random.default_rng(seed).uniform(lower, upper, (samples, n)))
    return np.array(points).T


def inverse_inertia_bounds(model, samples: int = INERTIA_SAMPLES,
                           seed: int = INERTIA_SEED) -> np.ndarray:
    """(n,) the largest row sums ``max_q sum_j |M(q)^-1_ij|`` (1/(kg m^2)) over the sampled
    configurations: a torque disturbance bounded by ``D`` per joint moves joint ``i``'s
    acceleration by at most ``D`` times entry ``i``."""
    Q = _sampled_configurations(model, samples, seed)
    n = model.n
    blocks = np.asarray(model.functions["M"].map(Q.shape[1])(Q, model.p))
    inverses = np.linalg.inv(blocks.reshape(n, Q.shape[1], n).transpose(1, 0, 2))
    return np.abs(inverses).sum(axis=2).max(axis=0)


def gravity_compensated(model, linear) -> np.ndarray:
    """``A`` of the arm under the feedforward ``G(q) + F(dq)`` (and ``V``): ``A + B [dG/dq,
    dF/d(dq)]`` at the operating point, the plant a law that cancels gravity and the model's
    own joint friction acts on (the gravity stiffness ``-M^-1 dG/dq`` and the viscous damping
    ``-M^-1 b`` removed; ``dG/dq`` is 0 at ``q* = 0`` for the planar arms, which have no
    friction terms; the Coulomb term ``fc sign(dq)`` has no derivative away from 0)."""
    import casadi as ca

    n = model.n
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    dG = ca.jacobian(model.functions["G"](q, model.p), q)
    friction = model.functions.get("friction")
    dF = ca.jacobian(friction(dq, model.p), dq) if friction is not None else ca.SX(n, n)
    stiffness = ca.Function("stiffness", [q, dq], [ca.horzcat(dG, dF)])
    K = np.asarray(stiffness(linear.q_op, np.zeros(n)), dtype=float)
    return linear.A + linear.B @ K


def bandwidth_weights(model, q, omega: float, integral: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(Q, R)`` of the bandwidth design about ``q`` (module docstring): ``R =
    diag(M(q))^-2`` and ``Q`` for the state ``[q, dq]`` or, with ``integral``, ``[q, dq, x_e]``."""
    n = model.n
    R = np.diag(1 / np.diag(model.M(q)) ** 2)
    if integral:
        Q = np.diag(np.concatenate([3 * omega ** 4 * np.ones(n), 3 * omega ** 2 * np.ones(n),
                                    omega ** 6 * np.ones(n)]))
    else:
        Q = np.diag(np.concatenate([omega ** 4 * np.ones(n), 2 * omega ** 2 * np.ones(n)]))
    return Q, R


def limit_weights(model, integral: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(Q, R)`` by Bryson's rule from the URDF's limits (module docstring)."""
    limits = model.limits
    lower, upper = np.array(limits.lower, dtype=float), np.array(limits.upper, dtype=float)
    half = (upper - lower) / 2
    half = np.where(np.isfinite(half) & (half > 0), half, FALLBACKS["half_range"])
    velocity = np.array(limits.velocity, dtype=float)
    velocity = np.where(np.isfinite(velocity) & (velocity > 0), velocity, FALLBACKS["velocity"])
    effort = np.array(limits.effort, dtype=float)
    effort = np.where(np.isfinite(effort) & (effort > 0), effort, FALLBACKS["effort"])
    diagonal = [1 / half ** 2, 1 / velocity ** 2]
    if integral:
        diagonal.append(1 / (half * FALLBACKS["integral_time"]) ** 2)
    return np.diag(np.concatenate(diagonal)), np.diag(1 / effort ** 2)


def friction_bands(model, timing: LoopTiming) -> tuple[float, ...] | None:
    """The band ``e_b`` (rad per joint) of the laws' Coulomb compensation
    (:mod:`sim.controllers.model_terms`): within it the compensation is the stiffness
    ``k = fc / e_b`` (N m/rad), the largest whose crossover on the joint alone,
    ``|k / (M_i (j w)^2 + b_i j w)| = 1``, stays at or below ``w_c = FRICTION_PHASE / (T +
    lag)``, where the loop's lag costs ``FRICTION_PHASE`` rad of phase, and that leaves the
    joint's mode damped, ``zeta = c_i / (2 sqrt(k M_i)) >= FRICTION_DAMPING`` with ``c_i = b_i
    + 2 BANDWIDTH M_i`` (its own damping and the design's):

        k_max,i = min(w_c sqrt((M_i w_c)^2 + b_i^2), c_i^2 / (4 zeta^2 M_i)),
        e_b,i = fc_i / k_max,i,

    with ``M_i = 1 / max_q sum_j |M(q)^-1_ij|`` (:func:`inverse_inertia_bounds`: with every
    joint held so stiffly, the loop's fastest modes are those of ``M^-1 diag(k)``, whose
    eigenvalues Gershgorin's theorem bounds by the row sums; ``1 / M_ii`` alone let xArm7's
    ideal loop reach ``|lambda| dt = 1.02`` with a radius of 1.08) and ``b_i``, ``fc_i`` the
    model's viscous and Coulomb coefficients; 0 for a joint without Coulomb friction. None for
    a model without friction terms."""
    from sim.controllers.model_terms import friction_coefficients  # (CasADi: lazily)

    coefficients = friction_coefficients(model)
    if coefficients is None:
        return None
    b, fc = (np.asarray(c, dtype=float).ravel() for c in coefficients)
    lightest = 1.0 / inverse_inertia_bounds(model)
    w = FRICTION_PHASE / (timing.period + timing.lag)
    k_max = w * np.sqrt((lightest * w) ** 2 + b ** 2)
    # and no stiffer than leaves the joint's mode damped: with its own damping b and the
    # design's, about 2 BANDWIDTH M (every per-arm design puts its poles near the bandwidth),
    # zeta = c / (2 sqrt(k M)) >= FRICTION_DAMPING
    damping = b + 2 * BANDWIDTH * lightest
    k_max = np.minimum(k_max, damping ** 2 / (4 * FRICTION_DAMPING ** 2 * lightest))
    return tuple(float(v) for v in np.where(fc > 0, fc / k_max, 0.0))


def friction_design(model, timing: LoopTiming) -> dict:
    """``{"friction_band": ...}`` (:func:`friction_bands`) for a model with friction terms not
    all zero, else ``{}``: the part of every law's per-arm design that compensates the model's
    joint friction at the reference velocity (:mod:`sim.controllers.model_terms`)."""
    from sim.controllers.model_terms import friction_coefficients  # (CasADi: lazily)

    coefficients = friction_coefficients(model)
    if coefficients is None or not any(np.any(np.asarray(c, dtype=float) != 0)
                                       for c in coefficients):
        return {}  # no friction terms, or all zero (Kinova's URDF): nothing to compensate
    return {"friction_band": friction_bands(model, timing)}

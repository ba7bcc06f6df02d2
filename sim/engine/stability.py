"""A closed loop's stability, predicted before it runs: poles, RK4's limit, the sampled loop.

About the operating point ``x* = [q*, 0]`` (reference ``q_r = q*`` held, ``u* = G(q*)``,
the law's states at their start ``xi0``), with ``z = [x; xi]``:

    dz/dt = A_p z + B_p u       (A_p = d[f; integrand]/dz,  B_p = d[f; integrand]/du)
    u     = K z                  (K = d output / dz)

- **continuous poles**: the eigenvalues of ``A_p + B_p K``;
- **the engine's step** (RK4 at ``dt`` with ``u`` held over the step) is, for this linear
  loop, exactly ``z+ = Phi z`` with ``X = A_p dt``,

      Phi(dt) = R(X) + S(X) dt B_p K,   R(X) = I + X + X^2/2 + X^3/6 + X^4/24,
                                        S(X) = I + X/2 + X^2/6 + X^3/24,

  stable when its spectral radius is at most 1 (a pole ``lambda`` alone needs
  ``|R(lambda dt)| <= 1``: on the real axis ``|lambda| dt <= 2.785``);
- **a sampled law** (period ``T = N dt``, delay ``d`` periods): ``u`` held over ``N`` steps
  of the plant, the command applied ``d`` periods late,

      z_(k+1) = R^N z_k + sum_(j<N) R^j S dt B_p u_(k-d),   u_k = K z_k,

  whose spectral radius (on the state ``[z, u_(k-1) .. u_(k-d)]``) is the sampled loop's.

``largest_stable_dt`` is the largest step at which ``Phi`` (or the sampled map at the
same period) keeps a radius at most 1, found by bisection.

What the check does **not** cover: large motions (it is a linearisation at one pose),
switching terms (``sign`` has no derivative, ``|s|^(1/2)`` none at ``s = 0``: a law that
defines ``linear_output`` is linearised through it, without them, and entries of ``K`` that
are still not differentiable are left out; the report says so), saturation, friction and quantisation, and a
sampled law's own integrator states are integrated with the plant rather than once per
period. A loop that is unstable in continuous time is reported, not refused: that is the
design's doing (a reading that diverges on purpose), not the step's. A sampled loop
predicted unstable is reported too, not refused: torque limits often bound what the linear
loop would amplify (docs/hardware.md shows LQRT at a 10 ms period diverging, and slower
sampling degrading the others without divergence).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from sim.controllers.base import ReferenceSample
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import SimulationSettings

__all__ = ["StabilityReport", "check_stability", "RK4_REAL_LIMIT", "TOLERANCE"]

#: RK4's stability limit on the negative real axis, |lambda| dt (R(-2.785) = 1)
RK4_REAL_LIMIT = 2.785
#: A spectral radius up to 1 + TOLERANCE counts as stable (integrators and held states
#: give modes on the unit circle)
TOLERANCE = 1e-9


@dataclass(frozen=True)
class StabilityReport:
    """The check of one law on one arm (module docstring).

    Attributes
    ----------
    controller : str
    poles : ndarray (complex)
        Continuous closed-loop poles (1/s).
    dt : float
        The step checked (s).
    step_radius : float
        Spectral radius of the engine's step map at ``dt`` (continuous law), or of the
        sampled map at ``period`` (sampled law).
    period, delay : float, int
        The control period (s, None for a law computed at every step) and delay (periods).
    largest_stable_dt : float
        The largest step with a radius at most 1 (s; inf if every step tried is stable).
    notes : tuple of str
        What was left out of the linearisation.
    """

    controller: str
    poles: np.ndarray
    dt: float
    step_radius: float
    period: float | None = None
    delay: int = 0
    largest_stable_dt: float = math.inf
    notes: tuple = field(default=())

    @property
    def fastest(self) -> float:
        """The largest ``|lambda|`` of the continuous poles (1/s)."""
        return float(np.abs(self.poles).max()) if self.poles.size else 0.0

    @property
    def continuous_stable(self) -> bool:
        return bool(np.all(self.poles.real <= 1e-9 * max(1.0, self.fastest)))

    @property
    def numerically_stable(self) -> bool:
        """Whether the step (or the sampled loop) keeps the loop's stability."""
        return self.step_radius <= 1 + TOLERANCE

    @property
    def will_blow_up(self) -> bool:
        """A continuous-time stable loop that the integration step makes unstable (a law
        computed at every step): the run is refused. A sampled loop's instability is only
        reported (:attr:`sampling_unstable`): saturation often bounds it."""
        return self.period is None and self.continuous_stable and not self.numerically_stable

    @property
    def sampling_unstable(self) -> bool:
        """A continuous-time stable loop whose sampling (period and delay) makes it unstable."""
        return self.period is not None and self.continuous_stable and not self.numerically_stable

    def refusal(self, model: str) -> str:
        """One line: the law, the fastest mode, the largest stable step and ways out."""
        where = (f"sampled at {self.period:g} s" if self.period else f"at dt = {self.dt:g} s")
        return (f"{self.controller} on {model} is numerically unstable {where}: its fastest "
                f"mode has |lambda| = {self.fastest:.4g} 1/s (|lambda| dt = "
                f"{self.fastest * self.dt:.3g}; RK4 holds up to {RK4_REAL_LIMIT} on the real "
                f"axis), radius {self.step_radius:.4g} > 1; it is stable for dt <= "
                f"{self.largest_stable_dt:.3g} s: use --dt {_below(self.largest_stable_dt)}, a "
                f"lower bandwidth or larger input weight, or --force to run it anyway")


def _below(dt: float) -> str:
    """A round step below ``dt`` (one significant figure)."""
    if not math.isfinite(dt) or dt <= 0:
        return "smaller"
    exponent = math.floor(math.log10(dt))
    return f"{math.floor(dt / 10 ** exponent) * 10 ** exponent:.0e}".replace("e-0", "e-")


def _finite(matrix: np.ndarray, what: str, notes: list) -> np.ndarray:
    bad = ~np.isfinite(matrix)
    if bad.any():
        notes.append(f"{int(bad.sum())} entries of {what} are not differentiable at the "
                     "operating point (switching terms) and were left out")
    return np.where(bad, 0.0, matrix)


def _linear_loop(model, controller, q_star, inside_layer: bool = False
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    """``(A_p, B_p, K)`` at the operating point (module docstring) and the notes."""
    n, notes = model.n, []
    x, u = ca.SX.sym("x", 2 * n), ca.SX.sym("u", n)
    xi = ca.SX.sym("xi", controller.n_states)
    q_star = np.asarray(q_star, dtype=float)
    ref = ReferenceSample(q=ca.DM(q_star), dq=ca.DM.zeros(n), ddq=ca.DM.zeros(n))
    x_star = np.concatenate([q_star, np.zeros(n)])
    xi0 = np.asarray(ca.evalf(controller.initial_state(ca.DM(x_star), ref)), dtype=float).ravel() \
        if controller.n_states else np.zeros(0)
    z = ca.vertcat(x, xi)
    rate = ca.vertcat(model.functions["f"](x, u, model.p),
                      controller.integrand(x, xi, ref, u) if controller.n_states else ca.SX(0, 1))
    smooth = getattr(controller, "linear_output", None)  # a law's part with derivatives
    layered = inside_layer and "phi" in getattr(controller, "gains", {})
    if smooth is not None:
        notes.append("linearised inside its boundary layer (sat(s/phi) as s/phi)" if layered
                     else getattr(controller, "linear_note",
                                  "linearised without its switching terms (linear_output)"))
        law = smooth(x, xi, ref, inside_layer=True) if layered else smooth(x, xi, ref)
    else:
        law = controller.output(x, xi, ref)
    jac = ca.Function("loop", [x, xi, u], [ca.jacobian(rate, z), ca.jacobian(rate, u),
                                           ca.jacobian(law, z)])
    A_p, B_p, K = (np.asarray(m, dtype=float) for m in jac(x_star, xi0, model.G(q_star)))
    return _finite(A_p, "the plant's Jacobian", notes), _finite(B_p, "B", notes), \
        _finite(K, "the law's gain", notes), notes


def _rk4_parts(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    eye = np.eye(X.shape[0])
    X2 = X @ X
    X3 = X2 @ X
    return eye + X + X2 / 2 + X3 / 6 + X3 @ X / 24, eye + X / 2 + X2 / 6 + X3 / 24


def _radius(A_p, B_p, K, dt: float, steps: int = 1, delay: int = 0) -> float:
    """Spectral radius of the loop stepped by RK4 at ``dt``, the law held ``steps`` steps and
    applied ``delay`` periods late."""
    R, S = _rk4_parts(A_p * dt)
    if steps == 1:
        Ad, Bd = R, S @ B_p * dt
    else:
        Ad, acc, power = np.eye(R.shape[0]), np.zeros_like(R), np.eye(R.shape[0])
        for _ in range(steps):
            acc, power = acc + power, power @ R
        Ad, Bd = power, acc @ S @ B_p * dt
    if not (np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd))):
        return math.inf
    nz, nu = Ad.shape[0], Bd.shape[1]
    if delay == 0:
        Phi = Ad + Bd @ K
    else:  # state [z, u_(k-1), .., u_(k-delay)]; the oldest command is applied
        size = nz + delay * nu
        Phi = np.zeros((size, size))
        Phi[:nz, :nz] = Ad
        Phi[:nz, nz + (delay - 1) * nu:] = Bd
        Phi[nz:nz + nu, :nz] = K
        for j in range(1, delay):
            Phi[nz + j * nu:nz + (j + 1) * nu, nz + (j - 1) * nu:nz + j * nu] = np.eye(nu)
    with np.errstate(all="ignore"):
        values = np.linalg.eigvals(Phi)
    return float(np.abs(values).max()) if np.all(np.isfinite(values)) else math.inf


def _largest_stable(radius_at, start: float) -> float:
    """The largest step ``h`` with ``radius_at(h) <= 1 + TOLERANCE``: from ``start``, double
    while stable (inf if still stable at 1e4 ``start``) or halve while not (0 if still not at
    1e-12 ``start``), then bisect between the last stable and unstable steps."""
    def stable(h: float) -> bool:
        return radius_at(h) <= 1 + TOLERANCE

    good, bad = (start, None) if stable(start) else (None, start)
    while bad is None:
        if good > 1e4 * start:
            return math.inf
        good, bad = (2 * good, None) if stable(2 * good) else (good, 2 * good)
    while good is None:
        if bad < 1e-12 * start:
            return 0.0
        good, bad = (bad / 2, bad) if stable(bad / 2) else (None, bad / 2)
    while bad / good > 1.001:
        mid = math.sqrt(good * bad)
        good, bad = (mid, bad) if stable(mid) else (good, mid)
    return good


def check_stability(model, controller, settings: SimulationSettings,
                    hardware: HardwareProfile | None = None, q=None,
                    inside_layer: bool = False) -> StabilityReport:
    """:class:`StabilityReport` of ``controller`` on ``model`` at ``settings.dt`` (and the
    profile's control period and delay, if any) about ``q`` (default 0, rad or m).

    ``inside_layer`` linearises a law with a boundary layer inside it (``sat(s / phi)`` as
    ``s / phi``): whether the loop can rest in the layer, rather than whether a run blows up
    (a bounded switching term cannot make it, the default check leaves it out)."""
    hardware = HardwareProfile() if hardware is None else hardware
    q_star = np.zeros(model.n) if q is None else np.asarray(q, dtype=float)
    with np.errstate(all="ignore"):  # a step too large overflows: it is then unstable
        A_p, B_p, K, notes = _linear_loop(model, controller, q_star, inside_layer)
        poles = np.linalg.eigvals(A_p + B_p @ K)
        dt, delay = settings.dt, int(hardware.delay or 0)
        sampled = hardware.period is not None and hardware.period > dt * (1 + 1e-9)
        period = hardware.period if sampled else None
        steps = max(1, round(period / dt)) if sampled else 1

        def radius_at(h: float) -> float:
            return _radius(A_p, B_p, K, h, steps, delay)

        # the search starts near RK4's limit for the fastest pole, whatever dt is
        fastest = float(np.abs(poles).max()) if poles.size else 0.0
        start = RK4_REAL_LIMIT / fastest if fastest > 0 else dt
        return StabilityReport(controller=getattr(controller, "name", type(controller).__name__),
                               poles=poles, dt=dt, step_radius=radius_at(dt), period=period,
                               delay=delay, largest_stable_dt=_largest_stable(radius_at, start),
                               notes=tuple(notes))

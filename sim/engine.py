"""The closed loop as one CasADi graph: plant, controller, RK4, integrator states.

For a control step ``dt`` and ``N`` steps, with ``t_k = k dt``:

    u_k      = controller.output(x_k, xi_k, ref(t_k))          (zero-order hold)
    [x; xi]  <- RK4 over [t_k, t_k + dt] of
               dx/dt  = f(x, u_k + d(t), p)                      (plant, eq. 3)
               dxi/dt = controller.integrand(x, xi, ref(t), u_k)

``p`` are the plant's parameters (the controller keeps the nominal ones it was
designed with), ``ref`` the per-link references of :mod:`sim.scenarios` and
``d(t)`` a joint torque disturbance, per joint
``d_i(t) = a_i [t_k >= t_i] + b_i sin(w_i t)`` from ``[a_i, t_i, b_i, w_i]``.

The controller's gains are either baked into the graph (the default: the
compiled code is specific to them) or, with ``runtime_gains``, an input
``theta`` (one compiled code for any gains, for sweeps and tuning).

The horizon function ``run(x0, p, r, d, theta[, w]) -> (z0, z, u)`` returns the
samples ``z_k = [k, x_k, xi_k]`` and the torques ``u_k`` (held on ``[t_k, t_{k+1})``).
:func:`build_run` states it with ``mapaccum`` in blocks (so that per-run inputs are
repeated per block of :data:`BLOCK_STEPS` steps, not per step); that form runs in
the CasADi virtual machine. The compiled form is :mod:`sim.driver`: the same
:func:`build_step` and :func:`build_init` in one C loop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from sim.controllers.base import ReferenceSample
from sim.integrators import rk4_step

__all__ = ["SimulationSettings", "reference_sample", "disturbance_torque", "symbolic_gains",
           "build_step", "build_init", "build_run", "BLOCK_STEPS"]

BLOCK_STEPS = 1000  # steps per inner mapaccum block


@dataclass(frozen=True)
class SimulationSettings:
    """Control step and horizon.

    Attributes
    ----------
    dt : float
        Control sampling period and RK4 step (s), paper: 0.1 ms.
    duration : float
        Simulated time (s), a whole multiple of ``dt``.
    divergence_bound : float
        A run counts as diverged once any |q_i| (rad) or |dq_i| (rad/s)
        exceeds this bound or becomes non-finite.
    """

    dt: float = 1e-4
    duration: float = 10.0
    divergence_bound: float = 100.0

    def __post_init__(self):
        for name in ("dt", "duration", "divergence_bound"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        if self.dt > self.duration:
            raise ValueError(f"dt = {self.dt!r} s must not exceed duration = {self.duration!r} s")
        steps = self.duration / self.dt
        if abs(steps - round(steps)) > 1e-6 * steps:
            raise ValueError(f"duration = {self.duration!r} s must be a whole multiple of "
                             f"dt = {self.dt!r} s")

    @property
    def steps(self) -> int:
        """Number of control steps ``N``."""
        return int(round(self.duration / self.dt))


def reference_sample(r, t, n: int) -> ReferenceSample:
    """``q_r = c + a sin(w t + phi)`` and its derivatives from ``r = [c, a, w, phi] * n``."""
    c, a, w, phi = (ca.vertcat(*[r[4 * i + j] for i in range(n)]) for j in range(4))
    arg = w * t + phi
    return ReferenceSample(q=c + a * ca.sin(arg), dq=a * w * ca.cos(arg),
                           ddq=-a * w * w * ca.sin(arg))


def disturbance_torque(d, t, t_k, dt: float, n: int):
    """``d_i(t) = a_i [t_k >= t_i] + b_i sin(w_i t)`` (N m) from ``d = [a, t_i, b, w] * n``.

    The step switches at control instants ``t_k`` (held over the step, like u), so a
    step time on the grid acts from exactly that instant and RK4 never straddles the
    jump; ``t`` is the stage time for the smooth sine.
    """
    a, t_on, b, w = (ca.vertcat(*[d[4 * i + j] for i in range(n)]) for j in range(4))
    return a * ca.if_else(t_k + 1e-9 * dt >= t_on, 1, 0) + b * ca.sin(w * t)


def symbolic_gains(controller, runtime_gains: bool):
    """``(controller, theta)``: with ``runtime_gains`` a copy that reads its gains from
    the symbol ``theta`` (see :class:`sim.controllers.base.Gains`), else the controller
    itself (gains baked in) and an empty ``theta``."""
    if not runtime_gains:
        return controller, ca.SX.sym("theta", 0)
    if not hasattr(controller, "with_symbolic_gains"):
        raise ValueError(f"controller {controller.name!r} has no gains that can be runtime inputs")
    return controller.with_symbolic_gains()


def build_step(model, controller, dt: float, runtime_gains: bool = False,
               exogenous: bool = False) -> ca.Function:
    """``step(z, p, r, d, theta[, w]) -> (z_next, u)`` with ``z = [k, x, xi]``, ``t = k dt``.

    ``theta`` holds the controller's gains when ``runtime_gains`` is set, else it is
    empty. With ``exogenous``, ``w = [n_q, n_dq, tau_w]`` (3n) is this step's sample
    of measurement noise on q (rad) and dq (rad/s), which the controller sees added
    to the state, and of a torque disturbance (N m) added to u; all held over the step.
    """
    controller, theta = symbolic_gains(controller, runtime_gains)
    n, n_xi = model.n, controller.n_states
    n_p = model.p.size
    z = ca.SX.sym("z", 1 + 2 * n + n_xi)
    p, r, d = ca.SX.sym("p", n_p), ca.SX.sym("r", 4 * n), ca.SX.sym("d", 4 * n)
    w_k = ca.SX.sym("w", 3 * n if exogenous else 0)
    noise = w_k[: 2 * n] if exogenous else 0
    torque_noise = w_k[2 * n:] if exogenous else 0
    k, state = z[0], z[1:]
    t = k * dt
    x, xi = state[: 2 * n], state[2 * n:]
    u = controller.output(x + noise, xi, reference_sample(r, t, n))
    f = model.functions["f"]

    def rhs(tau, wz, held):
        xs, xis = wz[: 2 * n], wz[2 * n:]
        ref = reference_sample(r, t + tau, n)
        dx = f(xs, held + disturbance_torque(d, t + tau, t, dt, n) + torque_noise, p)
        return ca.vertcat(dx, controller.integrand(xs + noise, xis, ref, held))

    z_next = ca.vertcat(k + 1, rk4_step(rhs, state, u, dt))
    # one node per distinct subexpression: the controller's M, V, G at x_k and the
    # first RK4 stage share their trigonometry
    z_next, u = ca.cse([z_next, u])
    inputs, names = [z, p, r, d, theta], ["z", "p", "r", "d", "theta"]
    if exogenous:
        inputs, names = inputs + [w_k], names + ["w"]
    return ca.Function("step", inputs, [z_next, u], names, ["z_next", "u"])


def _horizon(step: ca.Function, steps: int, z0, constants: list, per_step: list):
    """Stacked ``z_1..z_steps`` and ``u_0..u_{steps-1}`` from ``z0``, in blocks.

    ``constants`` are the step's inputs shared by every step; ``per_step`` those
    with one column per step (shape (rows, steps)).
    """
    blocks, tail = divmod(steps, BLOCK_STEPS)
    zs, us = [], []
    z = z0
    if blocks:
        inner = step.mapaccum("block", BLOCK_STEPS)
        symbols = [ca.MX.sym(step.name_in(i), *step.sparsity_in(i).shape) for i in range(step.n_in())]
        for i in range(1 + len(constants), step.n_in()):  # one block of columns per call
            symbols[i] = ca.MX.sym(step.name_in(i), step.sparsity_in(i).shape[0], BLOCK_STEPS)
        Zb, Ub = inner(*symbols)
        block = ca.Function("block", symbols, [Zb[:, -1], Zb, Ub])
        head = [w[:, : blocks * BLOCK_STEPS] for w in per_step]
        _, Z, U = block.mapaccum("blocks", blocks)(z, *constants, *head)
        zs.append(Z)
        us.append(U)
        z = Z[:, -1]
    if tail:
        rest = [w[:, blocks * BLOCK_STEPS:] for w in per_step]
        Z, U = step.mapaccum("tail", tail)(z, *constants, *rest)
        zs.append(Z)
        us.append(U)
    return ca.horzcat(*zs), ca.horzcat(*us)


def build_init(model, controller, runtime_gains: bool = False) -> ca.Function:
    """``init(x0, r, theta) -> xi0``: the controller's initial states for ``x0`` and ``ref(0)``."""
    controller, theta = symbolic_gains(controller, runtime_gains)
    n = model.n
    x0, r = ca.SX.sym("x0", 2 * n), ca.SX.sym("r", 4 * n)
    xi0 = controller.initial_state(x0, reference_sample(r, 0.0, n))
    return ca.Function("init", [x0, r, theta], [ca.SX(xi0)], ["x0", "r", "theta"], ["xi0"])


def build_run(model, controller, settings: SimulationSettings, step: ca.Function | None = None,
              init: ca.Function | None = None, name: str = "run",
              runtime_gains: bool = False, exogenous: bool = False) -> ca.Function:
    """``run(x0, p, r, d, theta[, w]) -> (z0, z, u)`` over ``settings.steps`` steps.

    ``z = [k, x, xi]`` per sample: ``z0`` (nz, 1) at ``t = 0`` and ``z`` (nz, N)
    at ``t_1..t_N``; ``u`` (n, N). Returning ``z`` as the integrator carries it
    lets the caller map the outputs straight into one (N+1, nz) array. With
    ``exogenous``, ``w`` (3n, N) holds each step's noise and torque sample (see
    :func:`build_step`). ``step`` and ``init`` may be passed when already built
    (by :func:`build_step` and :func:`build_init` with the same model,
    controller, ``settings.dt``, ``runtime_gains`` and ``exogenous``).
    """
    n, N = model.n, settings.steps
    if step is None:
        step = build_step(model, controller, settings.dt, runtime_gains, exogenous)
    init = build_init(model, controller, runtime_gains) if init is None else init
    x0 = ca.MX.sym("x0", 2 * n)
    p = ca.MX.sym("p", model.p.size)
    r, d = ca.MX.sym("r", 4 * n), ca.MX.sym("d", 4 * n)
    theta = ca.MX.sym("theta", *step.sparsity_in(4).shape)
    inputs, names = [x0, p, r, d, theta], ["x0", "p", "r", "d", "theta"]
    per_step = []
    if exogenous:
        per_step = [ca.MX.sym("w", 3 * n, N)]
        inputs, names = inputs + per_step, names + ["w"]
    z0 = ca.vertcat(0, x0, init(x0, r, theta))
    Z, U = _horizon(step, N, z0, [p, r, d, theta], per_step)
    # dense outputs: callers map them onto dense arrays, and CasADi writes only
    # the nonzeros of a sparse output (an initial state of structural zeros, say)
    outputs = [ca.densify(v) for v in (z0, Z, U)]
    return ca.Function(name, inputs, outputs, names, ["z0", "z", "u"])

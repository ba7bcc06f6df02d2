"""The closed loop as one CasADi graph: plant, controller, RK4, integrator states.

For a control step ``dt`` and ``N`` steps, with ``t_k = k dt``:

    u_k      = controller.output(x_k, xi_k, ref(t_k))          (zero-order hold)
    [x; xi]  <- RK4 over [t_k, t_k + dt] of
               dx/dt  = f(x, u_k + d(t), p)                      (plant, eq. 3)
               dxi/dt = controller.integrand(x, xi, ref(t), u_k)

``p`` are the plant's parameters (the controller keeps the nominal ones it was
designed with), ``ref`` the per-link references and ``d(t)`` a joint torque
disturbance, both laid out as :mod:`sim.engine.layout` describes.

The controller's gains are either baked into the graph (the default: the
compiled code is specific to them) or, with ``runtime_gains``, an input
``theta`` (one compiled code for any gains, for sweeps and tuning).

The horizon function ``run(x0, p, r, d, theta[, w]) -> (z0, z, u)`` returns the
samples ``z_k = [k, x_k, xi_k]`` and the torques ``u_k`` (held on ``[t_k, t_{k+1})``).
:func:`build_run` states it with ``mapaccum`` in blocks (so that per-run inputs are
repeated per block of :data:`BLOCK_STEPS` steps, not per step); that form runs in
the CasADi virtual machine. The compiled form is :mod:`sim.engine.driver`: the same
:func:`build_step` and :func:`build_init` in one C loop.
"""
from __future__ import annotations

import casadi as ca

from sim.controllers.base import ReferenceSample
from sim.engine.integrators import rk4_step
from sim.engine.layout import DISTURBANCE, REFERENCE, RUN_OUTPUTS, RunLayout, exogenous_layout
from sim.engine.settings import SimulationSettings

__all__ = ["reference_sample", "disturbance_torque", "symbolic_gains", "run_layout",
           "build_step", "build_init", "build_run", "BLOCK_STEPS"]

BLOCK_STEPS = 1000  # steps per inner mapaccum block


def reference_sample(r, t, n: int) -> ReferenceSample:
    """``q_r = offset + amplitude sin(omega t + phase)`` and its derivatives (:data:`REFERENCE`)."""
    c, a, w, phi = (REFERENCE.column(r, name, n) for name in REFERENCE.fields)
    arg = w * t + phi
    return ReferenceSample(q=c + a * ca.sin(arg), dq=a * w * ca.cos(arg),
                           ddq=-a * w * w * ca.sin(arg))


def disturbance_torque(d, t, t_k, dt: float, n: int):
    """``d_i(t) = step_i [t_k >= t_on_i] + sine_i sin(omega_i t)`` (N m, :data:`DISTURBANCE`).

    The step switches at control instants ``t_k`` (held over the step, like u), so a
    step time on the grid acts from exactly that instant and RK4 never straddles the
    jump; ``t`` is the stage time for the smooth sine.
    """
    a, t_on, b, w = (DISTURBANCE.column(d, name, n) for name in DISTURBANCE.fields)
    return a * ca.if_else(t_k + 1e-9 * dt >= t_on, 1, 0) + b * ca.sin(w * t)


def symbolic_gains(controller, runtime_gains: bool):
    """``(controller, theta)``: with ``runtime_gains`` a copy that reads its gains from
    the symbol ``theta`` (see :class:`sim.controllers.gains.GainsMixin`), else the
    controller itself (gains baked in) and an empty ``theta``."""
    if not runtime_gains:
        return controller, ca.SX.sym("theta", 0)
    if not hasattr(controller, "with_symbolic_gains"):
        raise ValueError(f"controller {controller.name!r} has no gains that can be runtime inputs")
    return controller.with_symbolic_gains()


def run_layout(model, controller, runtime_gains: bool = False, exogenous: bool = False) -> RunLayout:
    """The :class:`RunLayout` of ``controller`` on ``model`` with these options."""
    n_theta = controller.gain_vector().size if runtime_gains else 0
    return RunLayout.build(model.n, model.p.size, controller.n_states, n_theta, exogenous)


def _symbols(layout: RunLayout, names, theta) -> dict:
    """One SX symbol per named input (``z`` is the sample), ``theta`` the controller's."""
    rows = {p.name: p.rows for p in layout.inputs}
    rows["z"] = layout.sample.size
    return {name: theta if name == "theta" else ca.SX.sym(name, rows[name]) for name in names}


def build_step(model, controller, dt: float, runtime_gains: bool = False,
               exogenous: bool = False) -> ca.Function:
    """``step(z, p, r, d, theta[, w]) -> (z_next, u)`` with ``z = [k, x, xi]``, ``t = k dt``.

    ``theta`` holds the controller's gains when ``runtime_gains`` is set, else it is
    empty. With ``exogenous``, ``w = [noise_q, noise_dq, torque]`` (3n) is this step's
    sample of measurement noise on q (rad) and dq (rad/s), which the controller sees
    added to the state, and of a torque disturbance (N m) added to u; all held over
    the step.
    """
    layout = run_layout(model, controller, runtime_gains, exogenous)
    controller, theta = symbolic_gains(controller, runtime_gains)
    n = model.n
    sym = _symbols(layout, layout.step_inputs, theta)
    z, p, r, d = sym["z"], sym["p"], sym["r"], sym["d"]
    if exogenous:
        w = exogenous_layout(n).split(sym["w"])
        noise, torque_noise = ca.vertcat(w["noise_q"], w["noise_dq"]), w["torque"]
    else:
        noise, torque_noise = 0, 0
    parts = layout.sample.split(z)
    k, x, xi = parts["k"], parts["x"], parts["xi"]
    t = k * dt
    u = controller.output(x + noise, xi, reference_sample(r, t, n))
    f = model.functions["f"]
    n_x = 2 * n

    def rhs(tau, wz, held):
        xs, xis = wz[:n_x], wz[n_x:]
        ref = reference_sample(r, t + tau, n)
        dx = f(xs, held + disturbance_torque(d, t + tau, t, dt, n) + torque_noise, p)
        return ca.vertcat(dx, controller.integrand(xs + noise, xis, ref, held))

    z_next = ca.vertcat(k + 1, rk4_step(rhs, ca.vertcat(x, xi), u, dt))
    # one node per distinct subexpression: the controller's M, V, G at x_k and the
    # first RK4 stage share their trigonometry
    z_next, u = ca.cse([z_next, u])
    names = list(layout.step_inputs)
    return ca.Function("step", [sym[name] for name in names], [z_next, u], names, ["z_next", "u"])


def build_init(model, controller, runtime_gains: bool = False) -> ca.Function:
    """``init(x0, r, theta) -> xi0``: the controller's initial states for ``x0`` and ``ref(0)``."""
    layout = run_layout(model, controller, runtime_gains)
    controller, theta = symbolic_gains(controller, runtime_gains)
    sym = _symbols(layout, layout.init_inputs, theta)
    xi0 = controller.initial_state(sym["x0"], reference_sample(sym["r"], 0.0, model.n))
    names = list(layout.init_inputs)
    return ca.Function("init", [sym[name] for name in names], [ca.SX(xi0)], names, ["xi0"])


def _horizon(step: ca.Function, steps: int, z0, inputs: dict, per_step: set):
    """Stacked ``z_1..z_steps`` and ``u_0..u_{steps-1}`` from ``z0``, in blocks.

    ``inputs`` maps every input name of ``step`` but ``z`` to its value: one column,
    or one column per step (shape (rows, steps)) for the names in ``per_step``.
    """
    names = step.name_in()[1:]
    blocks, tail = divmod(steps, BLOCK_STEPS)
    zs, us = [], []
    z = z0
    if blocks:
        inner = step.mapaccum("block", BLOCK_STEPS)
        symbols = [ca.MX.sym("z", *step.sparsity_in("z").shape)]
        for name in names:  # one block of columns per call for the per-step inputs
            rows = step.sparsity_in(name).shape[0]
            symbols.append(ca.MX.sym(name, rows, BLOCK_STEPS if name in per_step else 1))
        Zb, Ub = inner(*symbols)
        block = ca.Function("block", symbols, [Zb[:, -1], Zb, Ub])
        head = [inputs[k][:, : blocks * BLOCK_STEPS] if k in per_step else inputs[k] for k in names]
        _, Z, U = block.mapaccum("blocks", blocks)(z, *head)
        zs.append(Z)
        us.append(U)
        z = Z[:, -1]
    if tail:
        rest = [inputs[k][:, blocks * BLOCK_STEPS:] if k in per_step else inputs[k] for k in names]
        Z, U = step.mapaccum("tail", tail)(z, *rest)
        zs.append(Z)
        us.append(U)
    return ca.horzcat(*zs), ca.horzcat(*us)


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
    layout = run_layout(model, controller, runtime_gains, exogenous)
    N = settings.steps
    if step is None:
        step = build_step(model, controller, settings.dt, runtime_gains, exogenous)
    init = build_init(model, controller, runtime_gains) if init is None else init
    sym = {}
    for port in layout.inputs:
        sym[port.name] = ca.MX.sym(port.name, port.rows, N if port.per_step else 1)
    xi0 = init.call({name: sym[name] for name in layout.init_inputs})["xi0"]
    z0 = ca.vertcat(0, sym["x0"], xi0)
    per_step = {p.name for p in layout.inputs if p.per_step}
    Z, U = _horizon(step, N, z0, sym, per_step)
    # dense outputs: callers map them onto dense arrays, and CasADi writes only
    # the nonzeros of a sparse output (an initial state of structural zeros, say)
    outputs = [ca.densify(v) for v in (z0, Z, U)]
    return ca.Function(name, [sym[n] for n in layout.names], outputs, list(layout.names),
                       list(RUN_OUTPUTS))

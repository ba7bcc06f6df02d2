"""The closed loop as one CasADi graph: plant, controller, hardware, RK4, metrics.

For a step ``dt`` and ``t_k = k dt``, the continuous law of the study (no sampled hardware):

    u_cmd,k  = controller.output(x_k + n_x, xi_k, ref(t_k))
    u_k      = sat(u_cmd,k)                                     (held over the step)
    [x; xi]  <- RK4 over [t_k, t_k + dt] of
               dx/dt  = f(x, u_k + d(t) + tau_w - tau_f(dq), p)   (plant, eq. 3)
               dxi/dt = controller.integrand(x + n_x, xi, ref(t), u_cmd,k)

``p`` are the plant's parameters (the controller keeps the nominal ones it was designed
with), ``ref`` the per-link references and ``d(t)`` a joint torque disturbance, both laid
out as :mod:`sim.engine.layout` describes; ``n_x`` and ``tau_w`` the optional per-step
noise and torque (``w``); ``sat`` and the joint friction ``tau_f`` come from the hardware
inputs ``hw`` (:mod:`sim.engine.hardware`). A loop built without ``LoopOptions.disturbance``
or ``LoopOptions.plant_effects`` leaves those terms out of its code (the study's loop needs
neither, and its step is that much cheaper); with them, zero inputs are the identity and
zero, bit for bit. A sampled-data law (``LoopOptions.sampled``) instead evaluates the law and its
Euler-integrated states only at control instants, through the encoder, rate filter and delay
line of :mod:`sim.engine.hardware`, and holds the applied torque in between.

After the plant step, :mod:`sim.engine.online_metrics` accumulates the measures of the new
sample with the reference at ``t_k+1``, which ``z`` carries to the next step's law (one
evaluation of the reference per sample), so that ``z`` carries everything a run needs and
runs proceed in chunks of any size.

The controller's gains are either baked into the graph (the default: the compiled code is
specific to them) or, with ``runtime_gains``, an input ``theta`` (one compiled code for any
gains, for sweeps and tuning). ``step`` and ``init`` are the building blocks; the compiled
horizon is :mod:`sim.engine.backends.driver`, the virtual-machine one :func:`build_chunk`.
:func:`build_controller_step` and :func:`build_controller_init` are the sampled-data
controller alone, and :func:`build_plant_step` the plant's RK4 step alone: the same
sub-graphs, which :mod:`sim.export` writes as standalone C.
"""
from __future__ import annotations

import casadi as ca

from sim.controllers.base import ReferenceSample
from sim.engine.collect import collected, regroup_pays
from sim.engine.integrators import rk4_step
from sim.engine.layout import (
    DISTURBANCE,
    METRIC_SETTINGS,
    REFERENCE,
    STEP_OUTPUTS,
    LoopOptions,
    RunLayout,
    accumulator_layout,
    exogenous_layout,
    hardware_layout,
    sampled_state_layout,
)
from sim.engine.online_metrics import initial_accumulators, update_sample, update_torque

__all__ = ["reference_sample", "disturbance_torque", "joint_friction", "saturate",
           "symbolic_gains", "run_layout", "build_step", "build_init", "build_chunk",
           "default_regroup", "plant_function", "plant_rates", "build_plant_step",
           "build_controller_step", "build_controller_init", "CONTROLLER_STEP_IN",
           "CONTROLLER_STEP_OUT"]


def reference_sample(r, t, n: int) -> ReferenceSample:
    """``q_r = offset + amplitude sin(omega t + phase)`` and its derivatives (:data:`REFERENCE`)."""
    c, a, w, phi = (REFERENCE.column(r, name, n) for name in REFERENCE.fields)
    arg = w * t + phi
    return ReferenceSample(q=c + a * ca.sin(arg), dq=a * w * ca.cos(arg),
                           ddq=-a * w * w * ca.sin(arg))


def _pack_reference(ref: ReferenceSample):
    """The ``ref`` block of ``z``: ``[q_r, dq_r, ddq_r]``."""
    return ca.vertcat(ref.q, ref.dq, ref.ddq)


def _unpack_reference(block, n: int) -> ReferenceSample:
    return ReferenceSample(q=block[:n], dq=block[n:2 * n], ddq=block[2 * n:])


def disturbance_torque(d, t, t_k, dt: float, n: int):
    """``d_i(t) = step_i [t_k >= t_on_i] + sine_i sin(omega_i t)`` (N m, :data:`DISTURBANCE`).

    The step switches at control instants ``t_k`` (held over the step, like u), so a
    step time on the grid acts from exactly that instant and RK4 never straddles the
    jump; ``t`` is the stage time for the smooth sine.
    """
    a, t_on, b, w = (DISTURBANCE.column(d, name, n) for name in DISTURBANCE.fields)
    return a * ca.if_else(t_k + 1e-9 * dt >= t_on, 1, 0) + b * ca.sin(w * t)


def joint_friction(dq, hw: dict):
    """``tau_f = b dq + c sign(dq)`` per joint (N m), ``sign(0) = 0``."""
    return hw["viscous"] * dq + hw["coulomb"] * ca.sign(dq)


def saturate(u, limit):
    """``min(max(u, -limit), limit)`` per joint; the identity for ``limit = inf``."""
    return ca.fmin(ca.fmax(u, -limit), limit)


def drive_limit(u, dq, hw: dict):
    """The drive's torque at joint speed ``dq``: the linear motor curve

        tau_avail = tau_max max(0, 1 - |dq| / w_0)   in the direction of motion,
        tau_max                                      against it (braking),

    with ``tau_max = torque_limit`` and ``w_0 = max_velocity`` (the no-load speed at the
    joint), and ``u`` clipped to ``[-tau_lo, tau_hi]``. With ``w_0 = inf`` both bounds are
    ``tau_max`` exactly and this is :func:`saturate`."""
    limit, speed = hw["torque_limit"], ca.fabs(dq)
    share = 1 - speed / hw["max_velocity"]
    driving = ca.if_else(share > 0, limit * share, 0)  # no inf * 0 for an unlimited drive
    high = ca.if_else(dq > 0, driving, limit)
    low = ca.if_else(dq < 0, driving, limit)
    return ca.fmin(ca.fmax(u, -low), high)


def symbolic_gains(controller, runtime_gains: bool):
    """``(controller, theta)``: with ``runtime_gains`` a copy that reads its gains from
    the symbol ``theta`` (see :class:`sim.controllers.gains.GainsMixin`), else the
    controller itself (gains baked in) and an empty ``theta``."""
    if not runtime_gains:
        return controller, ca.SX.sym("theta", 0)
    if not hasattr(controller, "with_symbolic_gains"):
        raise ValueError(f"controller {controller.name!r} has no gains that can be runtime inputs")
    return controller.with_symbolic_gains()


def run_layout(model, controller, options: LoopOptions = LoopOptions()) -> RunLayout:
    """The :class:`RunLayout` of ``controller`` on ``model`` with these options."""
    n_theta = controller.gain_vector().size if options.runtime_gains else 0
    return RunLayout.build(model.n, model.p.size, controller.n_states, n_theta, options)


def _symbols(layout: RunLayout, names, theta) -> dict:
    """One SX symbol per named input (``z`` is the sample), ``theta`` the controller's."""
    rows = {p.name: p.rows for p in layout.inputs}
    rows["z"] = layout.sample.size
    return {name: theta if name == "theta" else ca.SX.sym(name, rows[name]) for name in names}


def _measure_angles(q, hw: dict):
    """Encoder reading ``h_i round(q_i / h_i)`` per joint (``h = resolution``, n), or ``q_i``
    where ``h_i = 0``."""
    h = hw["resolution"]
    return ca.if_else(h > 0, h * ca.floor(q / h + 0.5), q)


def _delayed(command, line, delay, slots: int, n: int):
    """The command issued ``delay`` periods ago: ``command`` for 0, else ``line[delay - 1]``."""
    out = command
    for i in range(1, slots + 1):
        out = ca.if_else(delay == i, line[(i - 1) * n: i * n], out)
    return out


def default_regroup(model) -> bool:
    """The loops' default ``LoopOptions.regroup`` for ``model``: whether regrouping its
    ``f(x, u, p)`` pays (:func:`sim.engine.collect.regroup_pays`)."""
    return regroup_pays(model.functions["f"], ("p",))


def plant_function(model, options: LoopOptions) -> ca.Function:
    """The model's ``f(x, u, p)``, regrouped by :func:`sim.engine.collect.collected` for
    ``options.regroup``."""
    return collected(model.functions["f"], ("p",)) if options.regroup else model.functions["f"]


def plant_rates(model, xs, torque, p, hw: dict, options: LoopOptions, f=None):
    """``dx/dt = f(x, tau - tau_f(dq), p)`` of the plant (eq. 3), with the joint friction
    ``tau_f`` of ``hw`` subtracted for ``options.plant_effects`` and the rotors' inertia
    added to ``M(q)`` for ``options.armature``; ``xs = [q, dq]`` (2n), ``torque`` (n, N m).
    ``f`` is :func:`plant_function`'s (built here if None)."""
    n = model.n
    if options.plant_effects:
        torque = torque - joint_friction(xs[n:], hw)
    dx = (plant_function(model, options) if f is None else f)(xs, torque, p)
    if options.armature:  # M ddq_f = tau - h, so (M + diag(J_a)) ddq = M ddq_f
        inertia = model.functions["M"](xs[:n], p)
        ddq = ca.solve(inertia + ca.diag(hw["armature"]), ca.mtimes(inertia, dx[n:]))
        dx = ca.vertcat(dx[:n], ddq)
    return dx


def build_step(model, controller, dt: float, options: LoopOptions = LoopOptions()) -> ca.Function:
    """``step(z, p, r, d, theta, hw, m[, w]) -> (z_next, u, u_cmd)`` (see the module docstring).
    The default ``options`` run the model as derived; the simulator's choose per model
    (:func:`default_regroup`).

    ``u`` is the torque applied over the step (N m, after saturation, held), ``u_cmd`` the
    law's latest command. With ``exogenous``, ``w = [noise_q, noise_dq, torque]`` (3n) is this
    step's measurement noise on q (rad) and dq (rad/s), which the controller sees added to the
    state, and a torque disturbance (N m) added to u; all held over the step.
    """
    layout = run_layout(model, controller, options)
    law, theta = symbolic_gains(controller, options.runtime_gains)
    n = model.n
    sym = _symbols(layout, layout.step_inputs, theta)
    p, r, d = sym["p"], sym["r"], sym["d"]
    hw = hardware_layout(n).split(sym["hw"])
    m = METRIC_SETTINGS.split(sym["m"])
    w = (exogenous_layout(n, options.exogenous, options.reference_stream).split(sym["w"])
         if "w" in sym else {})
    if options.exogenous:
        noise, torque_noise = ca.vertcat(w["noise_q"], w["noise_dq"]), w["torque"]
    else:
        noise, torque_noise = 0, 0
    z = layout.sample.split(sym["z"])
    k, x, xi, u_last = z["k"], z["x"], z["xi"], z["u_last"]
    t = k * dt
    ref_k = _unpack_reference(z["ref"], n)  # = reference_sample(r, k dt), from the step before
    n_x = 2 * n

    if options.sampled:
        hold_layout = sampled_state_layout(n, options.delay_slots)
        u, u_cmd, xi_next, hold_next = _sampled_law(law, x, xi, u_last, noise,
                                                    hold_layout.split(z["hold"]), hw, ref_k,
                                                    k, dt, n, options)
        state = x
    else:
        u_cmd = law.output(x + noise, xi, ref_k)
        u = drive_limit(u_cmd, x[n:], hw) if options.plant_effects else u_cmd
        state = ca.vertcat(x, xi)

    plant = plant_function(model, options)

    # terms the loop's structure leaves out are exactly zero, not computed as zero
    def rhs(tau, wz, held):
        xs = wz[:n_x]
        torque = held + torque_noise
        if options.disturbance:
            torque = held + disturbance_torque(d, t + tau, t, dt, n) + torque_noise
        dx = plant_rates(model, xs, torque, p, hw, options, plant)
        if options.sampled:
            return dx
        return ca.vertcat(dx, law.integrand(xs + noise, wz[n_x:], reference_at(tau), u_cmd))

    # sample k+1's, and the next step's law's
    ref_next = (_unpack_reference(w["ref_next"], n) if options.reference_stream
                else reference_sample(r, (k + 1) * dt, n))

    def reference_at(tau):
        """The reference at ``t_k + tau`` (``tau`` = 0, dt/2 or dt, RK4's stages); the last
        stage's is sample k+1's (at ``(k + 1) dt``) when streamed or regrouped, else the sines
        evaluated again at ``k dt + dt``."""
        if tau == 0:
            return ref_k
        if tau == dt and (options.reference_stream or options.regroup):
            return ref_next
        if options.reference_stream:
            return _unpack_reference(w["ref_half"], n)
        return reference_sample(r, t + tau, n)

    stepped = rk4_step(rhs, state, u, dt)
    x_next = stepped[:n_x]
    if not options.sampled:
        xi_next = stepped[n_x:]
    acc = accumulator_layout(n).split(z["acc"])
    acc = update_torque(acc, k, u, u_last)
    acc = update_sample(acc, k + 1, x_next, ref_next.q, r, m, dt, n)
    parts = {"k": k + 1, "x": x_next, "xi": xi_next, "u_last": u,
             "acc": accumulator_layout(n).pack(**acc), "ref": _pack_reference(ref_next)}
    if options.sampled:
        parts["hold"] = hold_layout.pack(**hold_next)
    z_next = layout.sample.pack(**parts)
    # one node per distinct subexpression: the controller's M, V, G at x_k and the
    # first RK4 stage share their trigonometry
    z_next, u, u_cmd = ca.cse([z_next, u, u_cmd])
    names = list(layout.step_inputs)
    return ca.Function("step", [sym[name] for name in names], [z_next, u, u_cmd], names,
                       list(STEP_OUTPUTS))


def _sampled_law(law, x, xi, u_last, noise, hold: dict, hw: dict, ref_k, k, dt: float, n: int,
                 options: LoopOptions):
    """One step of the sampled-data controller (:mod:`sim.engine.hardware`).

    At a control instant (``phase == 0``) the law reads the measurement, commands, advances
    its states by one Euler step of the period and the drive takes the command of ``delay``
    periods ago; in between everything is held. Returns ``(u, u_cmd, xi_next, hold_next)``:
    the applied and commanded torques and the states after this step.
    """
    period = hw["period_steps"] * dt
    sample_now = hold["phase"] == 0
    noise_q, noise_dq = (noise[:n], noise[n:]) if options.exogenous else (0, 0)
    q_meas = _measure_angles(x[:n] + noise_q, hw)
    a = hw["rate_alpha"]
    differenced = (q_meas - hold["q_prev"]) / period
    filtered = ca.if_else(k == 0, hold["v_filt"], a * hold["v_filt"] + (1 - a) * differenced)
    rate = ca.if_else(a < 0, x[n:] + noise_dq, filtered)
    y = ca.vertcat(q_meas, rate)
    command = law.output(y, xi, ref_k)
    slots, line = options.delay_slots, hold["delay_line"]
    applied = _delayed(command, line, hw["delay"], slots, n)
    if options.plant_effects:
        applied = drive_limit(applied, x[n:], hw)

    def choose(new, old):
        return ca.if_else(sample_now, new, old)

    phase_next = hold["phase"] + 1
    hold_next = {"u_cmd": choose(command, hold["u_cmd"]),
                 "phase": ca.if_else(phase_next >= hw["period_steps"], 0, phase_next),
                 "q_prev": choose(q_meas, hold["q_prev"]),
                 "v_filt": choose(filtered, hold["v_filt"]),
                 "delay_line": choose(ca.vertcat(command, line[: (slots - 1) * n]), line)}
    xi_next = choose(xi + period * law.integrand(y, xi, ref_k, command), xi)
    return choose(applied, u_last), hold_next["u_cmd"], xi_next, hold_next


def build_init(model, controller, dt: float, options: LoopOptions = LoopOptions()) -> ca.Function:
    """``init(x0, r, theta, hw, m) -> z0``: the carried state at ``t = 0`` for ``x0``.

    The controller's states start at ``initial_state(x0, ref(0))`` (a sampled law: at the
    measured ``x0``), the torques at zero, the accumulators with sample 0.
    """
    layout = run_layout(model, controller, options)
    law, theta = symbolic_gains(controller, options.runtime_gains)
    n = model.n
    sym = _symbols(layout, layout.init_inputs, theta)
    x0, r = sym["x0"], sym["r"]
    hw = hardware_layout(n).split(sym["hw"])
    m = METRIC_SETTINGS.split(sym["m"])
    ref0 = (_unpack_reference(sym["r0"], n) if options.reference_stream
            else reference_sample(r, 0.0, n))
    parts = {"k": ca.DM(0), "x": x0, "u_last": ca.DM.zeros(n), "ref": _pack_reference(ref0)}
    if options.sampled:
        q_meas = _measure_angles(x0[:n], hw)
        parts["xi"] = ca.SX(law.initial_state(ca.vertcat(q_meas, x0[n:]), ref0))
        hold = sampled_state_layout(n, options.delay_slots)
        parts["hold"] = hold.pack(u_cmd=ca.DM.zeros(n), phase=ca.DM(0), q_prev=q_meas,
                                  v_filt=x0[n:], delay_line=ca.DM.zeros(options.delay_slots * n))
    else:
        parts["xi"] = ca.SX(law.initial_state(x0, ref0))
    acc = initial_accumulators(x0, ref0.q, r, m, dt, n)
    parts["acc"] = accumulator_layout(n).pack(**acc)
    names = list(layout.init_inputs)
    z0 = ca.densify(layout.sample.pack(**parts))
    return ca.Function("init", [sym[name] for name in names], [z0], names, ["z0"])


def build_chunk(step: ca.Function, steps: int, per_step: tuple[str, ...]) -> ca.Function:
    """``chunk(z, <step inputs>) -> (z_all (nz, steps), u (n, steps), u_cmd (n, steps))``:
    ``steps`` steps in the CasADi virtual machine (``mapaccum``); the per-step inputs take
    one column per step. The form of the horizon without a compiler."""
    names = step.name_in()
    mapped = step.mapaccum("chunk", steps)
    symbols = []
    for name in names:
        rows = step.sparsity_in(name).shape[0]
        symbols.append(ca.MX.sym(name, rows, steps if name in per_step else 1))
    outs = mapped(*symbols)
    return ca.Function("chunk", symbols, [ca.densify(o) for o in outs], names,
                       ["z_all", "u", "u_cmd"])


def build_plant_step(model, dt: float, options: LoopOptions = LoopOptions()) -> ca.Function:
    """``plant(x, u, p, hw) -> x_next``: one RK4 step of the plant alone (:func:`plant_rates`)
    with the torque ``u`` (n, N m) held, exactly as :func:`build_step` advances ``x = [q, dq]``
    (2n; rad, rad/s) under a sampled-data law (no disturbance, no noise). As for
    :func:`build_step`, the default ``options`` run the model as derived."""
    n = model.n
    x, u = ca.SX.sym("x", 2 * n), ca.SX.sym("u", n)
    p, hw_in = ca.SX.sym("p", model.p.size), ca.SX.sym("hw", hardware_layout(n).size)
    hw = hardware_layout(n).split(hw_in)
    plant = plant_function(model, options)
    x_next = rk4_step(lambda tau, xs, held: plant_rates(model, xs, held, p, hw, options, plant),
                      x, u, dt)
    return ca.Function("plant", [x, u, p, hw_in], [ca.cse(x_next)], ["x", "u", "p", "hw"],
                       ["x_next"])


#: Inputs and outputs of :func:`build_controller_step`, in order.
CONTROLLER_STEP_IN = ("q", "dq", "xi", "q_prev", "v_filt", "delay_line", "ref", "hw", "k")
CONTROLLER_STEP_OUT = ("tau", "xi_next", "q_prev_next", "v_filt_next", "delay_line_next",
                       "u_cmd")


def build_controller_step(model, controller, dt: float, options: LoopOptions) -> ca.Function:
    """One control instant of the sampled-data controller (:func:`build_step` at
    ``phase = 0``), as a function of its own state: the same subgraph, so the same numbers.

    ``(q, dq, xi, q_prev, v_filt, delay_line, ref, hw, k) -> (tau, xi_next, q_prev_next,
    v_filt_next, delay_line_next, u_cmd)``: ``q``, ``dq`` (n each; rad, rad/s) the angles
    before the encoder and the rates (read only without a rate filter, and by a torque-speed
    curve), ``ref = [q_r, dq_r, ddq_r]`` (3n), ``k`` 0 at the first instant (the rate filter
    starts from ``v_filt``) and 1 after; ``tau`` the torque to hold until the next instant.
    ``options`` must be sampled (its ``delay_slots`` and ``plant_effects`` are used)."""
    if not options.sampled:
        raise ValueError("build_controller_step needs the options of a sampled controller")
    n, slots = model.n, options.delay_slots
    sym = {name: ca.SX.sym(name, rows) for name, rows in
           zip(CONTROLLER_STEP_IN, (n, n, controller.n_states, n, n, slots * n, 3 * n,
                                    hardware_layout(n).size, 1))}
    hold = {"u_cmd": ca.DM.zeros(n), "phase": ca.DM(0), "q_prev": sym["q_prev"],
            "v_filt": sym["v_filt"], "delay_line": sym["delay_line"]}
    x = ca.vertcat(sym["q"], sym["dq"])
    u, u_cmd, xi_next, hold_next = _sampled_law(
        controller, x, sym["xi"], ca.DM.zeros(n), 0, hold, hardware_layout(n).split(sym["hw"]),
        _unpack_reference(sym["ref"], n), sym["k"], dt, n, options)
    outs = ca.cse([u, ca.SX(xi_next), hold_next["q_prev"], hold_next["v_filt"],
                   hold_next["delay_line"], u_cmd])
    return ca.Function("controller_step", [sym[name] for name in CONTROLLER_STEP_IN],
                       [ca.densify(o) for o in outs], list(CONTROLLER_STEP_IN),
                       list(CONTROLLER_STEP_OUT))


def build_controller_init(model, controller, options: LoopOptions) -> ca.Function:
    """The sampled-data controller's state at its start, as :func:`build_init` sets it:
    ``(q0, dq0, ref0, hw) -> (xi0, q_prev0, v_filt0)`` with ``q_prev0`` the encoder's reading
    of ``q0``, ``v_filt0 = dq0`` and ``xi0 = initial_state([q_prev0, dq0], ref0)``."""
    n = model.n
    q0, dq0 = ca.SX.sym("q0", n), ca.SX.sym("dq0", n)
    ref0, hw_in = ca.SX.sym("ref0", 3 * n), ca.SX.sym("hw", hardware_layout(n).size)
    q_meas = _measure_angles(q0, hardware_layout(n).split(hw_in))
    xi0 = ca.SX(controller.initial_state(ca.vertcat(q_meas, dq0), _unpack_reference(ref0, n)))
    outs = [ca.densify(o) for o in ca.cse([xi0, q_meas, dq0 + 0])]
    return ca.Function("controller_init", [q0, dq0, ref0, hw_in], outs,
                       ["q0", "dq0", "ref0", "hw"], ["xi0", "q_prev0", "v_filt0"])

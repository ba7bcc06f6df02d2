"""Run the compiled closed loop: one run, or a batch of runs in one call.

A :class:`Simulator` holds one designed controller on one model for one step and
horizon (and, optionally, one hardware profile). A run starts from ``init``'s carried
state and advances in chunks of :data:`CHUNK_STEPS` steps through a backend of
:mod:`sim.engine.backends` (the compiled C driver, or the CasADi virtual machine without a
compiler), so memory does not grow with the horizon: the measures accumulate inside the
loop (:mod:`sim.engine.online_metrics`), and a trajectory is kept only if asked for, every
``save_every``-th sample, in memory or streamed to a sink.
"""
from __future__ import annotations

import dataclasses
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Literal, get_args

import numpy as np

from armctl.base.words import listing
from sim.core.metrics import STEP_TAIL_S, RunMetrics
from sim.core.trajectory import Trajectory
from sim.engine.backends import saved_counts
from sim.engine.backends.cache import NATIVE_COMPILE_FLAGS, find_compiler, load_or_build
from sim.engine.backends.compiled import CompiledBackend
from sim.engine.backends.driver import DRIVE_SUFFIX, recorded_size, write_driver_source
from sim.engine.backends.vm import VMBackend
from sim.engine.graph import build_init, build_step, default_regroup, run_layout
from sim.engine.hardware import HardwareProfile
from sim.engine.layout import (
    RECORDED,
    RunLayout,
    hardware_layout,
    reference_flags,
    reference_input,
)
from sim.engine.online_metrics import finalize, metric_settings
from sim.engine.settings import MAX_STEPS, SimulationSettings

__all__ = ["Simulator", "EngineMode", "ENGINE_MODES", "CHUNK_STEPS", "MAX_STEPS"]

#: Requested engine: ``"auto"`` compiles (cached) when a C compiler exists, else
#: falls back to the VM; ``"vm"`` always runs the CasADi virtual machine.
EngineMode = Literal["auto", "vm"]
ENGINE_MODES: tuple[str, ...] = get_args(EngineMode)
#: Steps per call of the backend: bounds the memory of per-step inputs and recorded chunks.
CHUNK_STEPS = 1 << 16


class Simulator:
    """The closed loop of ``controller`` on ``model`` for ``settings``, ready to run.

    Parameters
    ----------
    model : sim.core.model.Model
        Plant; its parameters ``model.p`` are the default plant parameters.
    controller : sim.controllers.base.Controller
        Designed control law.
    settings : SimulationSettings
    mode : {"auto", "vm"}
        ``"auto"`` compiles (cached) when a C compiler exists, else uses the VM (as it does,
        after a one-line warning naming the cause, when compiling or loading fails).
    cache : path, optional
        Cache folder (default :func:`sim.engine.backends.cache.cache_dir`).
    runtime_gains : bool
        Make the controller's gains an input (``theta`` of :meth:`simulate`), so that
        one compiled code serves any gains; default: bake them in.
    exogenous : bool
        Accept per-step measurement noise and torque samples (``w`` of :meth:`simulate`).
    disturbance : bool
        Accept a torque disturbance (``d`` of :meth:`simulate`); without it the loop's code
        leaves the disturbance out, and a non-zero ``d`` is refused.
    hardware : sim.engine.hardware.HardwareProfile, optional
        Actuator, friction, sampling and sensor effects (default: the ideal loop). Its
        numbers are runtime inputs (``hw`` of :meth:`simulate` overrides them per run).
    reference_stream : bool
        Take the references as samples per step (:meth:`stream`), so that a scenario of any
        reference kind runs (``Scenario.streamed``: via points, recordings); default: the
        sines and steps of ``r``, evaluated inside the loop.
    regroup : bool, optional
        Regroup the plant's arithmetic for speed (:attr:`sim.engine.layout.LoopOptions.regroup`;
        results equal to rounding, not bit for bit, to those of the loop without it). Default
        (None): where it pays for the model (:func:`sim.engine.collect.regroup_pays`: the
        planar arms, not URDF chains); the choice is :attr:`options`' ``regroup``.

    Attributes
    ----------
    backend : {"compiled", "vm"}
        What runs: the compiled C loop or the CasADi virtual machine.
    cache_hit : bool
        Whether the compiled library came from the cache (False when built now or VM).
    layout : sim.engine.layout.RunLayout
        Names and shapes of the loop's inputs and carried state.

    Examples
    --------
    >>> from sim.core.model import load_model
    >>> from sim.core.scenarios import paper_cases
    >>> from sim.studies.common.runs import design_controller
    >>> from sim.studies.common.readings import resolve_reading
    >>> model = load_model("arm2")
    >>> ismc = design_controller("ismc", model, resolve_reading("paper"))
    >>> sim = Simulator(model, ismc, SimulationSettings(dt=1e-3, duration=1.0))
    >>> case = paper_cases()["I"]
    >>> traj = sim.simulate(case.x0, reference_input(case))
    >>> traj.q.shape, traj.u.shape, traj.status.completed
    ((1001, 2), (1000, 2), True)
    >>> traj.metrics.mse.round(4)          # rad^2 per link, eq. (33)
    array([0.3701, 0.0475])
    """

    def __init__(self, model, controller, settings: SimulationSettings, *,
                 mode: EngineMode = "auto", cache: Path | None = None, runtime_gains: bool = False,
                 exogenous: bool = False, disturbance: bool = False,
                 hardware: HardwareProfile | None = None, reference_stream: bool = False,
                 regroup: bool | None = None):
        if mode not in ENGINE_MODES:
            raise ValueError(f"mode {mode!r}; choose from {listing(ENGINE_MODES)}")
        if not (regroup is None or isinstance(regroup, bool)):
            raise ValueError(f"regroup {regroup!r}; choose from None, True and False")
        self.model, self.controller, self.settings = model, controller, settings
        self.hardware = HardwareProfile() if hardware is None else hardware
        self.hardware.check(model.n, settings.dt)
        self.options = dataclasses.replace(self.hardware.options(runtime_gains, exogenous,
                                                                 disturbance),
                                           reference_stream=reference_stream,
                                           regroup=default_regroup(model) if regroup is None
                                           else regroup)
        self.runtime_gains, self.exogenous = runtime_gains, exogenous
        self.layout: RunLayout = run_layout(model, controller, self.options)
        self.step = build_step(model, controller, settings.dt, self.options)
        self.init = build_init(model, controller, settings.dt, self.options)
        name = f"run_{controller.name}"

        if mode == "auto" and find_compiler() is None:
            warnings.warn(f"no C compiler found; running {name} in the CasADi virtual machine "
                          "(slower)", RuntimeWarning, stacklevel=2)
            mode = "vm"
        self.cache_hit = False
        self._cache, self._lanes = cache, {}
        self._backend = None
        if mode != "vm":
            # the step holds the model, the law, its gains, dt and the loop's structure
            key = [self.step.serialize()]

            def write_source(path):
                write_driver_source(path, name, self.step, self.layout)

            try:
                try:  # this CPU's instruction set, the same bits; else portable code
                    library, origin = load_or_build(name, key, write_source, cache,
                                                    symbol=name + DRIVE_SUFFIX,
                                                    flags=NATIVE_COMPILE_FLAGS)
                except RuntimeError:
                    if find_compiler() is None:
                        raise
                    library, origin = load_or_build(name, key, write_source, cache,
                                                    symbol=name + DRIVE_SUFFIX)
            except RuntimeError as err:  # the compiler failed, or its library does not load
                warnings.warn(f"{str(err).splitlines()[0]}; running {name} in the CasADi "
                              "virtual machine instead (slower)", RuntimeWarning, stacklevel=2)
            else:
                self._backend = CompiledBackend(library, name, self.layout)
                self.cache_hit = origin == "cached"
        if self._backend is None:
            self._backend = VMBackend(self.step, self.layout)
        self.backend = self._backend.kind

    # --- inputs -----------------------------------------------------------------------------

    def _inputs(self, x0, r, p, d, theta, hw, max_error_from) -> dict:
        """Every run input but ``w``, by name, defaults filled in and shapes checked."""
        st = self.settings
        if not self.runtime_gains:
            if theta is not None:
                raise ValueError("theta needs a Simulator built with runtime_gains=True")
            theta = np.zeros(0)
        elif theta is None:
            theta = self.controller.gain_vector()
        if hw is None:
            effort = self.model.limits.effort if self.hardware.uses_model_limits else None
            units = (self.model.limits.units["position"]
                     if self.hardware.encoder_counts is not None else None)
            hw = self.hardware.inputs(self.model.n, st.dt, effort, units)
        m = metric_settings(st.duration, st.dt, st.steps, st.divergence_bound, STEP_TAIL_S,
                            max_error_from)
        p = self.model.p if p is None else self.model.checked_parameters(p)
        extra = {}
        if self.options.reference_stream:
            if not hasattr(r, "references"):
                raise ValueError("r must be a Scenario for a Simulator built with "
                                 "reference_stream=True (its references are sampled per step)")
            extra["r0"] = np.concatenate([v[0] for v in r.sample(np.zeros(1))])
            r = reference_flags({i: ref.offset for i, ref in enumerate(r.references)
                                 if getattr(ref, "is_step", False)}, self.model.n)
        elif hasattr(r, "references"):  # a Scenario: the engine adapts it to its input
            if getattr(r, "streamed", False):
                raise ValueError(f"scenario {r.name!r} has references that are not sines or "
                                 "steps: it needs a Simulator built with reference_stream=True")
            r = reference_input(r)
        values = {"x0": x0, "p": p, "r": r, **extra,
                  "d": np.zeros(self.layout.port("d").rows) if d is None else d,
                  "theta": theta, "hw": hw, "m": m}
        checked = self.layout.checked(values)
        _check_hardware_inputs(checked["hw"], self.options, self.model.n)
        if not self.options.disturbance and checked["d"].any():
            raise ValueError("d (a torque disturbance) needs a Simulator built with "
                             "disturbance=True")
        return checked

    def prepare(self, x0, r, p=None, d=None, theta=None, hw=None,
                max_error_from: float | None = None) -> dict:
        """A run's constant inputs by name, defaults filled in and shapes checked (the
        arguments are those of :meth:`simulate`)."""
        return self._inputs(x0, r, p, d, theta, hw, max_error_from)

    def initial_state(self, inputs: dict) -> np.ndarray:
        """The carried state ``z`` at ``t = 0`` of a run with these inputs."""
        out = self.init.call({name: inputs[name] for name in self.layout.init_inputs})
        return np.asarray(out["z0"], dtype=float).ravel()

    _z0 = initial_state

    def metrics_of(self, z: np.ndarray, inputs: dict, steps: int) -> RunMetrics:
        """The measures of a run that reached the carried state ``z`` after ``steps`` steps."""
        st = self.settings
        return finalize(z[self.layout.sample.slice("acc")], self.model.n, steps, st.dt,
                        inputs["r"], st.divergence_bound)

    def lanes(self, math: str = "fast", width: int | None = None, cache: Path | None = None):
        """The SIMD lane backend of this loop (:mod:`sim.engine.backends.lanes`), compiled once
        per math mode and width; None without a C compiler, in VM mode, or when its library
        cannot be built or loaded (after a warning)."""
        key = (math, width, None if cache is None else str(cache))
        if key not in self._lanes:
            backend = None
            if self.backend == "compiled":
                from sim.engine.backends.lanes import LanesBackend

                try:
                    backend = LanesBackend(f"run_{self.controller.name}", self.step, self.layout,
                                           [self.step.serialize()],
                                           self._cache if cache is None else cache,
                                           width=width, math=math)
                except RuntimeError as err:  # as in __init__: one run at a time instead
                    warnings.warn(f"{str(err).splitlines()[0]}; running the lanes of run_"
                                  f"{self.controller.name} one at a time", RuntimeWarning,
                                  stacklevel=2)
            self._lanes[key] = backend
        return self._lanes[key]

    def stream(self, scenario, w=None):
        """The per-step input ``rows(start, count)`` of a run of ``scenario``: with
        ``reference_stream``, its reference sampled at ``t_k + dt/2`` and ``t_k + dt`` for
        ``k = start .. start + count - 1`` (:func:`~sim.engine.layout.exogenous_layout`), after
        the rows of ``w`` (``exogenous``: an array (N, 3n) or ``w(start, count)``, zeros if
        None); without it, ``w`` itself. One chunk at a time, so that memory stays bounded
        for any horizon."""
        if not self.options.reference_stream:
            return w
        dt, n = self.settings.dt, self.model.n

        def rows(start: int, count: int) -> np.ndarray:
            k = start + np.arange(count)
            parts = []
            if self.exogenous:
                chunk = (np.zeros((count, 3 * n)) if w is None else
                         w(start, count) if callable(w) else w[start: start + count])
                parts.append(np.asarray(chunk, dtype=float).reshape(count, 3 * n))
            for times in (k * dt + dt / 2, (k + 1) * dt):
                parts.extend(scenario.sample(times))
            return np.hstack(parts)
        return rows

    def _w_chunk(self, w, start: int, count: int):
        """Rows ``start .. start + count`` of ``w`` (an array or ``w(start, count)``), or None."""
        rows = self.layout.port("w").rows if "w" in self.layout.names else 0
        if not rows:
            if w is not None:
                raise ValueError("w needs a Simulator built with exogenous=True")
            return None
        if w is None:
            return np.zeros((count, rows))
        chunk = w(start, count) if callable(w) else w[start: start + count]
        chunk = np.ascontiguousarray(chunk, dtype=float)
        if chunk.shape != (count, rows):
            raise ValueError(f"w must give shape ({count}, {rows}) for steps {start}.."
                             f"{start + count - 1} (steps, {self.layout.port('w').meaning}), "
                             f"got {chunk.shape}")
        if not np.isfinite(chunk).all():
            row = int(np.flatnonzero(~np.isfinite(chunk).all(axis=1))[0])
            raise ValueError(f"w ({self.layout.port('w').meaning}) must be finite: step "
                             f"{start + row} is {chunk[row].tolist()}")
        return chunk

    # --- runs -------------------------------------------------------------------------------

    def simulate(self, x0, r, p=None, d=None, theta=None, w=None, *, hw=None,
                 save_every: int = 1, record: bool = True, sink=None,
                 max_error_from: float | None = None) -> Trajectory:
        """One run.

        Parameters
        ----------
        x0 : array_like (2n,)
            Initial state ``[q, dq]`` (rad, rad/s).
        r : Scenario or array_like (4n,)
            The references: a :class:`sim.core.scenarios.Scenario` (its references), or
            ``[offset, amplitude, omega, phase]`` per link
            (:data:`sim.engine.layout.REFERENCE`, :func:`sim.engine.layout.reference_input`).
        p : array_like, optional
            Plant parameters in manifest order (default: the model's).
        d : array_like (4n,), optional
            Torque disturbance, ``[step, t_on, sine, omega]`` per joint
            (:data:`sim.engine.layout.DISTURBANCE`, default none).
        theta : array_like, optional
            With ``runtime_gains``: the gain vector (default: the controller's).
        w : array_like (N, 3n) or callable, optional
            With ``exogenous``: per step noise on q (rad), on dq (rad/s) and a torque (N m);
            or ``w(start, count)`` returning those rows, so that long runs never hold the
            whole record.
        hw : array_like, optional
            Hardware inputs (:func:`sim.engine.layout.hardware_layout`; default: the
            profile's).
        save_every : int
            Keep every ``save_every``-th sample (and torque) of the trajectory.
        record : bool
            Keep the trajectory at all (False: only the measures and the status).
        sink : callable, optional
            ``sink(t, x, xi, u, u_cmd)`` receives the recorded rows chunk by chunk instead
            of keeping them; the returned trajectory then holds no samples.
        max_error_from : float, optional
            Time (s) from which the maximum error is measured (default: half the horizon).

        Returns
        -------
        Trajectory
            The kept samples (``t`` every ``save_every`` steps up to the end, or to the
            divergence), with ``status`` and ``metrics`` of the whole run.

        Raises
        ------
        ValueError
            An input of the wrong shape, or not finite (``x0`` may be: such a run diverges
            at t = 0), or ``p`` out of its range (:meth:`sim.core.model.Model.checked_parameters`:
            masses and lengths > 0, payload and gravity >= 0, as the manifest says); the
            message names the argument, its shape and units.
        """
        if not (isinstance(save_every, int) and save_every >= 1):
            raise ValueError(f"save_every = {save_every!r} must be a whole number >= 1")
        inputs = self._inputs(x0, r, p, d, theta, hw, max_error_from)
        return self.run(inputs, self.stream(r, w), save_every=save_every, record=record,
                        sink=sink)

    def run(self, inputs: dict, w=None, *, save_every: int = 1, record: bool = True,
            sink=None) -> Trajectory:
        """:meth:`simulate` for inputs from :meth:`prepare` (``w`` as there)."""
        st, n, layout = self.settings, self.model.n, self.layout
        z = self._z0(inputs)
        width = recorded_size(layout)
        keep = record and sink is None
        total_z, total_u = saved_counts(0, st.steps, save_every)
        if keep:
            rec_z = np.empty((total_z + 1, width))
            rec_u, rec_uc = np.empty((total_u, n)), np.empty((total_u, n))
        recorded = np.concatenate([z[layout.sample.slice(b)] for b in RECORDED])
        if sink is not None and record:
            sink(np.zeros(1), *self._split(recorded[None, :]), np.empty((0, n)), np.empty((0, n)))
        if keep:
            rec_z[0] = recorded
        done = saved_z = saved_u = 0
        while done < st.steps:
            count = min(CHUNK_STEPS, st.steps - done)
            if keep:
                views = rec_z[1 + saved_z:], rec_u[saved_u:], rec_uc[saved_u:]
            elif sink is not None and record:
                cz, cu = saved_counts(done, count, save_every)
                views = np.empty((cz, width)), np.empty((cu, n)), np.empty((cu, n))
            else:
                views = None, None, None
            z, taken = self._backend.run(z, inputs, self._w_chunk(w, done, count), count,
                                         save_every, *views)
            cz, cu = saved_counts(done, taken, save_every)
            if sink is not None and record:
                first = (saved_z + 1) * save_every
                sink(st.dt * (first + save_every * np.arange(cz)),
                     *self._split(views[0][:cz]), views[1][:cu], views[2][:cu])
            saved_z, saved_u, done = saved_z + cz, saved_u + cu, done + taken
            if taken < count:
                break
        metrics = self.metrics_of(z, inputs, done)
        if keep:
            x, xi = self._split(rec_z[: saved_z + 1])
            t = st.dt * (save_every * np.arange(saved_z + 1))
            u, u_cmd = rec_u[:saved_u], rec_uc[:saved_u]
        else:
            x, xi = np.empty((0, 2 * n)), np.empty((0, self.controller.n_states))
            t, u, u_cmd = np.empty(0), np.empty((0, n)), np.empty((0, n))
        return Trajectory(t=t, x=x, u=u, xi=xi, dt=st.dt, status=metrics.status,
                          metrics=metrics, u_cmd=u_cmd, save_every=save_every)

    def _split(self, rows: np.ndarray):
        """``(x, xi)`` columns of recorded rows."""
        n_x = 2 * self.model.n
        return rows[:, :n_x], rows[:, n_x:]

    def simulate_batch(self, x0, r, p=None, d=None, theta=None, *, w=None, hw=None,
                       reduce=None, threads: int = 2, record: bool = True,
                       max_error_from: float | None = None) -> list:
        """K runs, spread over ``threads`` threads; returns one result per run, in order.

        Each argument is either one vector (shared by all runs) or an array with one row per
        run; K is the largest number of rows. ``w(k)``, if given (needs ``exogenous``), makes
        run k's per-step input inside the worker (an (N, 3n) array, or a callable
        ``(start, count) -> rows``), so that K noise records never coexist.
        ``reduce(k, trajectory)``, if given, turns each trajectory into its result inside
        the worker, so a sweep keeps summaries; ``record=False`` keeps only measures. The
        compiled code releases the GIL, so threads run on separate cores.
        """
        shared = {"x0": x0, "r": r, "p": self.model.p if p is None else p,
                  "d": np.zeros(self.layout.port("d").rows) if d is None else d,
                  "theta": theta, "hw": hw}
        rows = {k: (None if v is None else np.atleast_2d(np.asarray(v, dtype=float)))
                for k, v in shared.items()}
        K = max(a.shape[0] for a in rows.values() if a is not None)
        for name, a in rows.items():
            if a is not None and a.shape[0] not in (1, K):
                raise ValueError(f"batch input {name} must have 1 or {K} rows, got {a.shape[0]}")
        if w is not None and not self.exogenous:
            raise ValueError("w needs a Simulator built with exogenous=True")

        def one(k: int):
            pick = {name: None if a is None else (a[0] if a.shape[0] == 1 else a[k])
                    for name, a in rows.items()}
            inputs = self._inputs(pick["x0"], pick["r"], pick["p"], pick["d"], pick["theta"],
                                  pick["hw"], max_error_from)
            traj = self.run(inputs, None if w is None else w(k), record=record)
            return traj if reduce is None else reduce(k, traj)

        if threads <= 1 or K == 1:
            return [one(k) for k in range(K)]
        with ThreadPoolExecutor(max_workers=threads) as pool:
            return list(pool.map(one, range(K)))


def _check_hardware_inputs(hw: np.ndarray, options, n: int) -> None:
    """Refuse per-run hardware inputs the compiled loop would silently ignore: a torque limit
    or friction given to a loop without plant effects, a delay longer than its delay line (it
    would act as no delay), or sampled-controller inputs (period, delay, encoder, rate
    filter) given to a continuous loop."""
    parts = hardware_layout(n).split(hw)
    if not options.plant_effects:
        given = [name for name in ("viscous", "coulomb") if parts[name].any()]
        given += [name for name in ("torque_limit", "max_velocity")
                  if np.isfinite(parts[name]).any()]
        if given:
            raise ValueError(f"hw sets {given}, which only a loop with plant effects honours; "
                             "build the Simulator with a profile that has an [actuator] or "
                             "[plant] key")
    if not options.armature and parts["armature"].any():
        raise ValueError("hw sets armature, which only a loop built for it honours; build the "
                         "Simulator with a profile that has actuator.armature")
    delay, steps = float(parts["delay"][0]), float(parts["period_steps"][0])
    if options.sampled:
        if not (delay == int(delay) and 0 <= delay <= options.delay_slots):
            raise ValueError(f"hw delay = {delay:g} periods; this loop's delay line holds 0.."
                             f"{options.delay_slots} (build the Simulator with a profile whose "
                             "delay is the longest one needed)")
        if not (steps == int(steps) and steps >= 1):
            raise ValueError(f"hw period_steps = {steps:g} must be a whole number >= 1")
        return
    ideal = {"period_steps": 1.0, "delay": 0.0, "resolution": 0.0, "rate_alpha": -1.0}
    given = [name for name, value in ideal.items() if np.any(np.asarray(parts[name]) != value)]
    if given:
        raise ValueError(f"hw sets {given}, which only a sampled-data loop honours; build the "
                         "Simulator with a profile that has a [controller] or [sensor] key")

"""The CasADi functions an export writes to C: the engine's own sub-graphs, so the same numbers.

An :class:`ExportFunctions` holds, for one designed law on one model under one sampled
hardware profile and step ``dt``:

- ``step``: one control instant of the engine's sampled-data controller
  (:func:`sim.engine.graph.build_controller_step`: encoder, rate filter, law, its states
  advanced once per period, delay line, torque limit), and ``init``, its state at the start
  (:func:`sim.engine.graph.build_controller_init`);
- ``reference``: ``t -> (q_r, dq_r, ddq_r)`` of the scenario
  (:func:`sim.engine.graph.reference_sample`, the engine's sines and steps), or, for a
  scenario the engine streams (via points, recordings), ``table``: the scenario's own samples
  at the control instants ``t_j = j P`` of the horizon, which are exactly what the engine's
  sampled law reads (:meth:`sim.engine.simulator.Simulator.stream` samples it at ``k dt``);
- ``plant``: one RK4 step of the plant at ``dt`` with the torque held
  (:func:`sim.engine.graph.build_plant_step`), for the harness only;

and the constant inputs they take: ``hw`` (the profile's runtime vector,
:func:`sim.engine.layout.hardware_layout`), ``r`` (the scenario's
:data:`sim.engine.layout.REFERENCE` record) and ``p`` (the plant's parameters).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sim.engine.graph import (
    build_controller_init,
    build_controller_step,
    build_plant_step,
    default_regroup,
    reference_sample,
)
from sim.engine.layout import REFERENCE, hardware_layout, reference_input

__all__ = ["ExportFunctions", "export_functions", "reference_table"]


@dataclass(frozen=True)
class ExportFunctions:
    """The functions of one export and their constant inputs (see the module docstring).

    Attributes
    ----------
    n, n_xi, delay_slots, period_steps : int
        Joints, the law's own states, the delay line's length (periods) and the control
        period in steps of ``dt``.
    dt, period : float
        The plant's RK4 step and the control period (s).
    hw : ndarray
        The hardware inputs (:func:`sim.engine.layout.hardware_layout` order).
    r : ndarray (4n,)
        The reference record, ``[offset, amplitude, omega, phase]`` per joint.
    p : ndarray
        The plant's parameters (manifest order).
    x0 : ndarray (2n,)
        The scenario's start ``[q0, dq0]`` (rad, rad/s).
    table : ndarray (J + 1, 3n) or None
        For a streamed scenario, ``[q_r, dq_r, ddq_r]`` at ``t_j = (j period_steps) dt``,
        ``j = 0 .. J`` (rad, rad/s, rad/s^2); None for sines and steps (``r``).
    """

    step: ca.Function
    init: ca.Function
    reference: ca.Function
    plant: ca.Function
    n: int
    n_xi: int
    delay_slots: int
    period_steps: int
    dt: float
    period: float
    hw: np.ndarray
    r: np.ndarray
    p: np.ndarray
    x0: np.ndarray
    table: np.ndarray | None = None

    def hw_index(self, name: str) -> int:
        """Index of the first entry of block ``name`` of ``hw``."""
        return hardware_layout(self.n).slice(name).start


def _reference_function(n: int) -> ca.Function:
    t, r = ca.SX.sym("t"), ca.SX.sym("r", REFERENCE.size(n))
    ref = reference_sample(r, t, n)
    outs = ca.cse([ref.q, ref.dq, ref.ddq])
    return ca.Function("reference", [t, r], outs, ["t", "r"], ["q", "dq", "ddq"])


def reference_table(scenario, period_steps: int, dt: float, steps: int) -> np.ndarray:
    """``[q_r, dq_r, ddq_r]`` (3n per row) of ``scenario`` at the control instants
    ``t_j = (j period_steps) dt`` of a run of ``steps`` steps, the times computed as the
    engine computes them (an integer times ``dt``)."""
    k = np.arange(0, steps + 1, period_steps)
    return np.hstack(scenario.sample(k * dt))


def export_functions(model, controller, profile, dt: float, scenario,
                     steps: int = 0) -> ExportFunctions:
    """The :class:`ExportFunctions` of ``controller`` on ``model`` under the sampled
    ``profile`` (a :class:`sim.engine.hardware.HardwareProfile`, checked for ``model.n``
    and ``dt``) for ``scenario`` (a :class:`sim.core.scenarios.Scenario`; one the engine
    streams is tabulated over a run of ``steps`` steps, :func:`reference_table`)."""
    n = model.n
    # the delay line holds exactly the delay (one slot at least); the engine's is longer
    # (MIN_DELAY_SLOTS), which changes no number: the slot read is the delay's
    # the engine's plant, so that the harness's run is the engine's bit for bit
    options = dataclasses.replace(profile.options(), delay_slots=max(1, profile.delay),
                                  regroup=default_regroup(model))
    effort = model.limits.effort if profile.uses_model_limits else None
    units = model.limits.units["position"] if profile.encoder_counts is not None else None
    hw = profile.inputs(n, dt, effort, units)
    period_steps = profile.period_steps(dt)
    return ExportFunctions(
        step=build_controller_step(model, controller, dt, options),
        init=build_controller_init(model, controller, options),
        reference=_reference_function(n),
        plant=build_plant_step(model, dt, options),
        n=n, n_xi=controller.n_states, delay_slots=options.delay_slots,
        period_steps=period_steps,
        dt=dt, period=period_steps * dt, hw=hw, r=_record(scenario, n),
        p=np.asarray(model.p, dtype=float), x0=np.asarray(scenario.x0, dtype=float),
        table=(reference_table(scenario, period_steps, dt, steps) if scenario.streamed
               else None))


def _record(scenario, n: int) -> np.ndarray:
    """The engine's reference record ``r`` of a scenario of sines and steps (zeros for a
    streamed one, whose reference is the table)."""
    return np.zeros(REFERENCE.size(n)) if scenario.streamed else reference_input(scenario)

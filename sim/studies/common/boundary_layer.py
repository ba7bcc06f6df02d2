"""Chattering mitigation: switching laws with ``sign(s)`` replaced by ``sat(s / phi)``.

For each boundary-layer width ``phi`` the nominal Cases run once; the study reports
MSE (summed over cases and links), total ECI (summed over cases) and the chattering
rates (total variation and reversals of u per second, summed over joints, averaged
over cases), beside ``phi = 0``, the paper's ``sign(s)``. ``phi`` is a runtime gain,
so the whole sweep compiles one closed loop per controller. Every registered
controller whose settings have a ``boundary_layer`` field takes part.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from sim.controllers import registry
from sim.core.scenarios import cases_for
from sim.engine.batch import run_batch
from sim.engine.hardware import HardwareProfile
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.readings import Reading
from sim.studies.common.runs import design_controller
from sim.studies.common.tables import grid, num

__all__ = ["phi_sweep", "format_sweep", "has_boundary_layer", "case_totals"]


def has_boundary_layer(controller: str) -> bool:
    """Whether the registered controller's settings have a ``boundary_layer`` field."""
    spec = registry().get(controller)
    return spec is not None and any(f.name == "boundary_layer"
                                    for f in dataclasses.fields(spec.settings))


def case_totals(metrics) -> dict:
    """The runs of every case summed into one row: MSE over cases and links (rad^2), ECI over
    cases (N^2 m^2 s), and the total-variation and reversal rates of the applied torque
    summed over joints and averaged over cases (N m/s, 1/s); ``{"diverged": True}`` if a run
    diverged."""
    if not all(m.completed for m in metrics):
        return {"diverged": True}
    return {"diverged": False, "mse_sum": float(sum(m.mse.sum() for m in metrics)),
            "eci_sum": float(sum(m.eci.sum() for m in metrics)),
            "tv_rate": float(np.mean([m.chattering["tv_rate"].sum() for m in metrics])),
            "reversal_rate": float(np.mean([m.chattering["reversal_rate"].sum()
                                            for m in metrics]))}


def phi_sweep(model, reading: Reading, settings: SimulationSettings, cases, controllers,
              phis, hardware: HardwareProfile | None = None, scenarios: dict | None = None,
              **batch) -> dict:
    """``{controller: [{"phi": 0 or phi, ...measures}, ...]}`` on the nominal plant (with the
    hardware profile, if any); every ``phi`` of a controller runs in one batch
    (:func:`sim.engine.batch.run_batch`, given the keywords ``batch``: lanes, math, threads).
    The ``cases`` are taken from ``scenarios`` (default: the study's default cases)."""
    every = cases_for(model, sine_start=reading.sine_start) if scenarios is None else scenarios
    chosen = [every[c] for c in cases]
    stream = any(getattr(c, "streamed", False) for c in chosen)

    def reference(c):
        return c if stream else reference_input(c)

    out = {}
    for name in controllers:
        plain = Simulator(model, design_controller(name, model, reading), settings,
                          hardware=hardware, reference_stream=stream)
        sign = run_batch(plain, [plain.prepare(c.x0, reference(c)) for c in chosen],
                         [plain.stream(c) for c in chosen] if stream else None, **batch)
        layered = design_controller(name, model, reading, boundary_layer=1.0)
        sim = Simulator(model, layered, settings, runtime_gains=True, hardware=hardware,
                        reference_stream=stream)
        thetas = [layered.with_gains(phi=phi * np.ones_like(layered.gains["phi"])).gain_vector()
                  for phi in phis]
        runs = [sim.prepare(c.x0, reference(c), theta=theta)
                for theta in thetas for c in chosen]
        metrics = run_batch(sim, runs, [sim.stream(c) for _ in thetas for c in chosen]
                            if stream else None, **batch)
        per_phi = [metrics[i: i + len(chosen)] for i in range(0, len(metrics), len(chosen))]
        out[name] = [{"phi": 0.0, **case_totals(sign)}] + [{"phi": float(phi), **case_totals(ms)}
                                                    for phi, ms in zip(phis, per_phi)]
    return out


def format_sweep(sweep: dict, where: str = "on the nominal plant") -> str:
    """The sweep as a text table; ``where`` completes its title."""
    body = []
    for name, rows in sweep.items():
        for r in rows:
            label = "0 (sign)" if r["phi"] == 0 else num(r["phi"], 3)
            if r["diverged"]:
                body.append([name, label, "diverged", "", "", ""])
                continue
            body.append([name, label, num(r["mse_sum"], 4), num(r["eci_sum"], 5),
                         num(r["tv_rate"], 4), num(r["reversal_rate"], 4)])
    header = ["Controller", "phi", "MSE, sum (rad^2)", "ECI, sum (N^2m^2s)", "TV(u)/s (N m/s)",
              "reversals/s"]
    return (f"Boundary layer sat(s/phi) {where}, cases summed\n" + grid(header, body))

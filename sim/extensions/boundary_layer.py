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
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.scenarios import paper_cases
from sim.study.report import grid, num
from sim.study.runner import design_controller
from sim.study.variants import Variant

__all__ = ["phi_sweep", "format_sweep", "has_boundary_layer"]


def has_boundary_layer(controller: str) -> bool:
    """Whether the registered controller's settings have a ``boundary_layer`` field."""
    spec = registry().get(controller)
    return spec is not None and any(f.name == "boundary_layer"
                                    for f in dataclasses.fields(spec.settings))


def _measure(sim: Simulator, scenarios, theta=None) -> dict:
    def summary(k, traj):
        m = traj.metrics
        if not m.completed:
            return None
        return (m.mse.sum(), m.eci.sum(), m.chattering["tv_rate"].sum(),
                m.chattering["reversal_rate"].sum())

    kwargs = {} if theta is None else {"theta": theta}
    out = sim.simulate_batch([c.x0 for c in scenarios], [c.reference_vector() for c in scenarios],
                             reduce=summary, record=False, **kwargs)
    if any(o is None for o in out):
        return {"diverged": True}
    m, e, tv, rev = np.array(out).T
    return {"diverged": False, "mse_sum": float(m.sum()), "eci_sum": float(e.sum()),
            "tv_rate": float(tv.mean()), "reversal_rate": float(rev.mean())}


def phi_sweep(model, variant: Variant, settings: SimulationSettings, cases, controllers,
              phis) -> dict:
    """``{controller: [{"phi": 0 or phi, ...measures}, ...]}`` on the nominal plant."""
    scenarios = [paper_cases(model.n, sine_start=variant.sine_start)[c] for c in cases]
    out = {}
    for name in controllers:
        plain = Simulator(model, design_controller(name, model, variant), settings)
        rows = [{"phi": 0.0, **_measure(plain, scenarios)}]
        layered = design_controller(name, model, variant, boundary_layer=1.0)
        sim = Simulator(model, layered, settings, runtime_gains=True)
        for phi in phis:
            theta = layered.with_gains(phi=phi * np.ones_like(layered.gains["phi"])).gain_vector()
            rows.append({"phi": float(phi), **_measure(sim, scenarios, theta)})
        out[name] = rows
    return out


def format_sweep(sweep: dict) -> str:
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
    return ("Boundary layer sat(s/phi) on the nominal plant, cases summed\n" + grid(header, body))

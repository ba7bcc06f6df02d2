"""Chattering mitigation: ISMC and OISMC with ``sign(s)`` replaced by ``sat(s / phi)``.

For each boundary-layer width ``phi`` the nominal Cases run once; the study reports
MSE (summed over cases and links), total ECI (summed over cases) and the chattering
rates (total variation and reversals of u per second, summed over joints, averaged
over cases), beside ``phi = 0``, the paper's ``sign(s)``. ``phi`` is a runtime gain,
so the whole sweep compiles one closed loop per controller.
"""
from __future__ import annotations

import numpy as np

from sim.metrics import chattering, eci, mse
from sim.model import load_model
from sim.scenarios import paper_cases
from sim.simulator import Simulator
from sim.study import design_controller
from sim.variants import resolve_variant

__all__ = ["phi_sweep", "format_sweep"]


def _measure(sim: Simulator, scenarios, theta=None) -> dict:
    dt = sim.settings.dt

    def summary(k, traj):
        case = scenarios[k]
        q_ref = case.reference_angles(traj.t)
        if not np.isfinite(traj.x).all():
            return None
        rates = chattering(traj.u, dt)
        return (mse(q_ref - traj.q).sum(), eci(traj.u, dt).sum(), rates["tv_rate"].sum(),
                rates["reversal_rate"].sum())

    kwargs = {} if theta is None else {"theta": theta}
    out = sim.simulate_batch([c.x0 for c in scenarios], [c.reference_vector() for c in scenarios],
                             reduce=summary, **kwargs)
    if any(o is None for o in out):
        return {"diverged": True}
    m, e, tv, rev = np.array(out).T
    return {"diverged": False, "mse_sum": float(m.sum()), "eci_sum": float(e.sum()),
            "tv_rate": float(tv.mean()), "reversal_rate": float(rev.mean())}


def phi_sweep(spec, cases, controllers, phis) -> dict:
    """``{controller: [{"phi": 0 or phi, ...measures}, ...]}`` on the nominal plant."""
    model = load_model(spec.model)
    variant = resolve_variant(spec.variant)
    scenarios = [paper_cases(model.n, sine_start=variant.sine_start)[c] for c in cases]
    out = {}
    for name in controllers:
        plain = Simulator(model, design_controller(name, model, variant), spec.settings)
        rows = [{"phi": 0.0, **_measure(plain, scenarios)}]
        layered = design_controller(name, model, variant, boundary_layer=1.0)
        sim = Simulator(model, layered, spec.settings, runtime_gains=True)
        for phi in phis:
            theta = layered.with_gains(phi=phi * np.ones_like(layered.gains["phi"])).gain_vector()
            rows.append({"phi": float(phi), **_measure(sim, scenarios, theta)})
        out[name] = rows
    return out


def format_sweep(sweep: dict) -> str:
    from sim.report import grid, num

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

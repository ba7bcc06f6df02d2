"""A study's results: ``results.json`` and one ``.npz`` per run, written atomically.

Layout of ``DIR``::

    results.json                     config, runs, paper, claims, closest readings
    trajectories/<case>_<ctl>.npz    t (N+1), q (N+1, n), dq (N+1, n), q_ref (N+1, n), u (N, n)

Runs of a variant other than ``paper`` are stored as ``<case>_<ctl>_<variant>.npz``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.outputs import atomic_write
from sim.scenarios import paper_cases
from sim.study.claims import evaluate_claims
from sim.study.gravity_floor import gravity_reference_eci
from sim.study.paper import distance_to_paper, paper_tables
from sim.study.runner import RunResult

__all__ = ["trajectory_name", "write_trajectory", "run_record", "study_results"]


def trajectory_name(result: RunResult) -> str:
    suffix = "" if result.variant == "paper" else f"_{result.variant}"
    return f"trajectories/{result.case}_{result.controller}{suffix}.npz"


def write_trajectory(out: Path, result: RunResult) -> str:
    """Save the run's arrays (see module docstring); returns the relative file name."""
    name = trajectory_name(result)
    traj = result.trajectory
    atomic_write(Path(out) / name, lambda h: np.savez(h, t=traj.t, q=traj.q, dq=traj.dq,
                                                      q_ref=result.q_ref, u=traj.u))
    return name


def run_record(result: RunResult, trajectory: str | None) -> dict:
    """The ``runs[]`` entry of results.json for one run."""
    return {"case": result.case, "controller": result.controller, "variant": result.variant,
            "backend": result.backend, "mse": result.mse, "eci": result.eci,
            "eci_total": result.eci_total, "step": result.step, "trajectory": trajectory,
            "error": result.error}


def study_results(model, settings, variants, cases, controllers, records, backends) -> dict:
    """The whole ``results.json`` of a ``sim.compare`` run: config, runs, the paper's
    tables, claims, distances to the paper and the gravity energy along the references.

    The paper's tables, and distances to them, are given for the 2-link arm only.
    """
    import casadi as ca

    two_links = model.n == 2
    primary = variants[0]
    scenarios = paper_cases(model.n, sine_start=primary.sine_start)
    return {
        "config": {"model": model.name,
                   "parameters": dict(zip(model.parameter_names, model.p.tolist())),
                   "cases": cases, "controllers": controllers,
                   "variants": {v.name: v.description for v in variants},
                   "dt": settings.dt, "duration": settings.duration, "steps": settings.steps,
                   "divergence_bound": settings.divergence_bound,
                   "integrator": "RK4 at the control step, zero-order hold on u",
                   "backend": backends,
                   "versions": {"casadi": ca.__version__, "numpy": np.__version__},
                   "units": {"time": "s", "angle": "rad", "mse": "rad^2", "eci": "N^2 m^2 s",
                             "overshoot": "%", "undershoot": "%"}},
        "runs": records,
        "paper": paper_tables() if two_links else None,
        "claims": [c for v in variants
                   for c in evaluate_claims(records, v.name, horizon=settings.duration, dt=settings.dt)],
        "closest_reading": {ctl: {v.name: distance_to_paper(records, ctl, v.name, dt=settings.dt,
                                                            horizon=settings.duration)
                                  for v in variants}
                            for ctl in controllers} if two_links else {},
        "gravity_reference_eci": {primary.name: {c: gravity_reference_eci(model, scenarios[c], settings)
                                                 for c in cases}},
    }

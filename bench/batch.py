"""A Monte Carlo batch through the engine: many runs, metrics only, no trajectories kept.

The link masses of the plant are drawn uniformly within +-``spread`` of the
nominal ones (seeded generator); the controller keeps its nominal design. The
runs cycle through the three cases. ``sim.metrics.mse`` and ``eci`` are
computed inside ``simulate_batch(reduce=...)``, in the worker threads, so each
trajectory is dropped as soon as it is measured.
"""
from __future__ import annotations

import numpy as np

from bench.study import CASES, Study
from bench.timing import Stopwatch

__all__ = ["engine_batch", "BATCH_SEED"]

BATCH_SEED = 20260513


def engine_batch(study: Study, sim, n_runs: int, *, seed: int = BATCH_SEED, spread: float = 0.2,
                 threads: int = 2) -> dict:
    """Run ``n_runs`` perturbed-plant runs of ``sim`` and summarise time and metrics.

    Parameters
    ----------
    study : Study
    sim : sim.engine.simulator.Simulator
        The (warm) simulator of one controller.
    n_runs : int
    seed : int
        Seed of the ``numpy.random.Generator`` that draws the masses.
    spread : float
        Relative half-width of the uniform mass distribution.
    threads : int
        Worker threads of ``simulate_batch``.
    """
    from sim.metrics import eci, mse

    rng = np.random.default_rng(seed)
    model, dt = study.model, sim.settings.dt
    names = [CASES[k % len(CASES)] for k in range(n_runs)]
    P = np.tile(model.p, (n_runs, 1))
    P[:, :2] *= rng.uniform(1 - spread, 1 + spread, size=(n_runs, 2))  # m1, m2
    X0 = np.array([study.scenarios[c].x0 for c in names])
    R = np.array([study.scenarios[c].reference_vector() for c in names])
    q_ref = {c: np.column_stack([ref.evaluate(sim.t) for ref in study.scenarios[c].references])
             for c in CASES}

    def reduce(k, traj):
        e = q_ref[names[k]] - traj.q
        return mse(e), eci(traj.u, dt), bool(np.isfinite(traj.x).all())

    with Stopwatch() as sw:
        results = sim.simulate_batch(X0, R, p=P, reduce=reduce, threads=threads)
    m = np.array([r[0] for r in results])
    c = np.array([r[1] for r in results])
    finite = sum(r[2] for r in results)
    return {
        "controller": sim.controller.name, "runs": n_runs, "threads": threads,
        "duration_s": sim.settings.duration, "dt": dt, "steps_per_run": sim.settings.steps,
        "seed": seed, "mass_spread": spread, "total_s": sw.seconds,
        "ms_per_run": sw.seconds / n_runs * 1e3,
        "ns_per_step": sw.seconds / (n_runs * sim.settings.steps) * 1e9,
        "finite_runs": int(finite),
        "mse_mean": m.mean(axis=0).tolist(), "mse_max": m.max(axis=0).tolist(),
        "eci_mean": c.mean(axis=0).tolist(), "eci_max": c.max(axis=0).tolist(),
    }

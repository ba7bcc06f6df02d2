"""Engine cost against horizon: one controller and case for several durations.

Each duration has its own compiled horizon function (the step count is part
of the cache key); it is built first, untimed, then the run alone is timed
(best of a few repeats). Linear growth shows as a constant ns per step.
"""
from __future__ import annotations

import resource
from pathlib import Path

from bench.study import Study
from bench.timing import Repeats, Stopwatch

__all__ = ["engine_scaling"]


def engine_scaling(study: Study, durations, dt: float, cache: Path, *, controller: str = "ismc",
                   case: str = "I", repeats: int = 3) -> list[dict]:
    """Time ``controller`` on ``case`` for each duration (s).

    Returns
    -------
    list of dict
        Per duration: ``duration_s``, ``steps``, ``build_s`` (construction of the
        Simulator, compiling if not cached), ``backend``, ``run`` (Repeats as a
        dict), ``ns_per_step`` (best), ``work_vector_mb`` (the compiled
        function's work memory, allocated per call) and ``minor_page_faults``
        per repeat (fresh memory touched by the run).
    """
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator

    run = next(r for r in study.runs if r.controller == controller and r.case == case)
    ctl = study.controllers[controller]
    rows = []
    for duration in durations:
        settings = SimulationSettings(dt=dt, duration=float(duration))
        with Stopwatch() as build:
            sim = Simulator(study.model, ctl, settings, cache=cache)
        times, faults = Repeats(), []
        for _ in range(repeats):
            before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            with Stopwatch() as sw:
                traj = sim.simulate(run.x0, run.r)
            times.add(sw.seconds)
            faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
            del traj
        rows.append({"duration_s": float(duration), "steps": settings.steps,
                     "build_s": build.seconds, "backend": sim.backend, "run": times.as_dict(),
                     "ns_per_step": times.best / settings.steps * 1e9,
                     "work_vector_mb": sim.function.sz_w() * 8 / 2**20,
                     "minor_page_faults": faults})
        del sim
    return rows

"""The tools users compare with, on the paper's nine runs: a NumPy RK4 loop, SciPy's
``solve_ivp`` (RK45, ``max_step = dt``, one call per control interval) and python-control's
``input_output_response``, and the engine's own fallback without a compiler (the CasADi
virtual machine), beside the engine and the hand-written C.

They are far slower, so each runs a short horizon and is reported per step; every one must
reproduce the engine's trajectory (the NumPy loop bit for bit, the adaptive solvers to their
tolerances), the engine running the model as derived (``regroup=False``), as the NumPy loop
does. No measures: these loops keep trajectories only.
"""
from __future__ import annotations

import numpy as np

from bench.study import Study
from bench.timing import Stopwatch

__all__ = ["context_benchmark"]


def context_benchmark(study: Study, horizons: dict[str, float], dt: float = 1e-4,
                      cache=None) -> dict:
    """ns per step of each baseline over ``horizons[name]`` s per run, and its agreement
    (``max |q - q_engine|``) with the engine over that horizon."""
    from bench.baselines.numpy_loop import simulate_numpy
    from bench.baselines.python_control import simulate_python_control
    from bench.baselines.scipy_ivp import simulate_scipy
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator

    def vm(law, x0, r, p, dt, steps, run=None):
        return vms[run.controller].simulate(x0, r).x, None

    methods = {"engine, CasADi VM (no compiler)": vm, "NumPy RK4 loop": simulate_numpy,
               "SciPy solve_ivp RK45": simulate_scipy,
               "python-control input_output_response": simulate_python_control}
    rows = {}
    for name, simulate in methods.items():
        duration = horizons[name]
        settings = SimulationSettings(dt=dt, duration=duration)
        seconds, worst, bitwise = 0.0, 0.0, 0
        # the loop as derived, which the NumPy loop reproduces bit for bit
        vms = {c: Simulator(study.model, ctl, settings, mode="vm", regroup=False)
               for c, ctl in study.controllers.items()} if simulate is vm else {}
        for run in study.runs:
            sim = Simulator(study.model, study.controllers[run.controller], settings, cache=cache,
                            regroup=False)
            engine = sim.simulate(run.x0, run.r)
            extra = {"run": run} if simulate is vm else {}
            with Stopwatch() as sw:
                x = simulate(study.law(run), run.x0, run.r, study.model.p, dt, settings.steps,
                             **extra)[0]
            seconds += sw.cpu
            dq = np.abs(x[:, :2] - engine.x[:, :2]).max()
            worst, bitwise = max(worst, float(dq)), bitwise + bool(dq == 0)
        rows[name] = {"horizon_s": duration, "steps_per_run": settings.steps,
                      "ns_per_step": seconds / (len(study.runs) * settings.steps) * 1e9,
                      "max_abs_dq_rad": worst, "bitwise_runs": bitwise, "runs": len(study.runs)}
    return rows

"""The engine: model + controller -> one closed-loop CasADi graph -> compiled horizon.

- :mod:`~sim.engine.settings`: step, horizon and divergence bound;
- :mod:`~sim.engine.layout`: every packed vector and port, described once;
- :mod:`~sim.engine.hardware`: actuator, friction, sampling and sensor profiles;
- :mod:`~sim.engine.integrators`: the one fixed-step integrator (RK4, held input);
- :mod:`~sim.engine.online_metrics`: the study's measures, accumulated in the loop;
- :mod:`~sim.engine.graph`: the closed-loop step and init, and the VM chunk;
- :mod:`~sim.engine.backends`: C from the step's instructions (scalar and SIMD lanes),
  its drivers, the on-disk cache, and the virtual-machine fallback;
- :mod:`~sim.engine.simulator`: runs and batches of runs, in chunks;
- :mod:`~sim.engine.batch`: many runs of one loop in lockstep, in SIMD lanes;
- :mod:`~sim.engine.stability`: the closed loop's stability, predicted before a run;
- the run record a simulation returns, :class:`sim.core.trajectory.Trajectory`.

``from sim.engine import Simulator, SimulationSettings`` works; the heavy modules are
imported on first use, so that importing the settings alone stays cheap.
"""
from __future__ import annotations

import importlib

__all__ = ["SimulationSettings", "Simulator", "Trajectory", "RunStatus", "SimulationDiverged"]

_HOME = {"SimulationSettings": "sim.engine.settings", "Simulator": "sim.engine.simulator",
         "Trajectory": "sim.core.trajectory", "RunStatus": "sim.core.trajectory",
         "SimulationDiverged": "sim.core.trajectory"}


def __getattr__(name: str):
    if name in _HOME:
        return getattr(importlib.import_module(_HOME[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

"""The engine: model + controller -> one closed-loop CasADi graph -> compiled horizon.

- :mod:`~sim.engine.settings`: step, horizon and divergence bound;
- :mod:`~sim.engine.layout`: every packed vector and port, described once;
- :mod:`~sim.engine.integrators`: the one fixed-step integrator (RK4, held input);
- :mod:`~sim.engine.graph`: the closed-loop step, init and the VM horizon;
- :mod:`~sim.engine.driver`: the C loop that drives the generated step;
- :mod:`~sim.engine.cache`: compile once, cache on disk, load back;
- :mod:`~sim.engine.simulator`: runs and batches of runs;
- :mod:`~sim.engine.trajectory`: a run and its status.

``from sim.engine import Simulator, SimulationSettings`` works; the heavy modules are
imported on first use, so that importing the settings alone stays cheap.
"""
from __future__ import annotations

import importlib

__all__ = ["SimulationSettings", "Simulator", "Trajectory", "RunStatus", "SimulationDiverged"]

_HOME = {"SimulationSettings": "settings", "Simulator": "simulator", "Trajectory": "trajectory",
         "RunStatus": "trajectory", "SimulationDiverged": "trajectory"}


def __getattr__(name: str):
    if name in _HOME:
        return getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

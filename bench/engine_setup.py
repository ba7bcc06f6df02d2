"""Set up the engine for the study: design, build or load, and report what it cost.

A cold setup uses an empty cache folder, so constructing each
:class:`sim.engine.simulator.Simulator` includes building the CasADi graph,
generating C, compiling it with gcc and loading it. A warm setup reuses that
folder, so the library is loaded from the cache. The VM setup builds the
graph and runs it in CasADi's virtual machine.
"""
from __future__ import annotations

from pathlib import Path

from bench.study import Study
from bench.timing import Stopwatch

__all__ = ["setup_engine"]


def setup_engine(study: Study, settings, *, cache: Path | None = None,
                 backend: str = "auto") -> tuple[dict, dict]:
    """One Simulator per controller of ``study``, timed.

    Parameters
    ----------
    study : Study
    settings : sim.engine.settings.SimulationSettings
    cache : path, optional
        Cache folder for compiled libraries (ignored by the VM).
    backend : {"auto", "vm"}

    Returns
    -------
    simulators : dict
        Controller name -> Simulator.
    timings : dict
        Controller name -> ``{"design_s", "construct_s", "backend"}``.
    """
    from sim.engine.simulator import Simulator
    from sim.study.runner import design_controller

    simulators, timings = {}, {}
    for name in study.controllers:
        with Stopwatch() as design:
            controller = design_controller(name, study.model, study.variant)
        with Stopwatch() as construct:
            sim = Simulator(study.model, controller, settings, mode=backend, cache=cache)
        simulators[name] = sim
        timings[name] = {"design_s": design.seconds, "construct_s": construct.seconds,
                         "backend": sim.backend, "cache_hit": sim.cache_hit}
    return simulators, timings

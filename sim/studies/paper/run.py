"""Run the paper's study: every (case, controller) under each reading, with metrics.

Each controller is designed once on the nominal model, compiled once, and run for all
requested cases in one batch (:func:`run_study`). :func:`run` does the whole study of a
:class:`~sim.studies.paper.spec.PaperSpec`: every reading's runs, each streamed to its
trajectory file as it is simulated (:class:`sim.core.saved_runs.TrajectoryFile`), then the
results (:class:`~sim.studies.paper.result.PaperResult`). A diverging run keeps its status
and its samples up to the divergence; the others are unaffected.
"""
from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from sim.core.saved_runs import TrajectoryFile, trajectory_about, trajectory_name
from sim.core.scenarios import cases_for
from sim.engine.hardware import HardwareProfile
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import EngineMode, Simulator
from sim.studies.common.cases import needs_stream, study_cases
from sim.studies.common.readings import Reading, resolve_reading
from sim.studies.common.runs import RunResult, design_controller, loop_timing
from sim.studies.paper.result import PaperResult, run_record, study_results
from sim.studies.paper.spec import PaperSpec

__all__ = ["run", "run_study"]


def run_study(model, cases: list[str], controllers: list[str], reading: Reading,
              settings: SimulationSettings, *, mode: EngineMode = "auto",
              hardware: HardwareProfile | None = None, save_every: int = 1, sinks=None,
              threads: int = 2, progress=None, feedforward: str = "as-designed",
              scenarios: dict | None = None) -> list[RunResult]:
    """All requested runs, in the order controllers x cases.

    Parameters
    ----------
    hardware : HardwareProfile, optional
        Actuator, friction, sampling and sensor effects (default: the ideal loop).
    save_every : int
        Keep every ``save_every``-th sample of each trajectory.
    sinks : callable, optional
        ``sinks(scenario, controller)`` returns a sink (see
        :meth:`~sim.engine.simulator.Simulator.simulate`) that receives the run's samples
        chunk by chunk, or None to keep them in memory; a run with a sink keeps none.
    threads : int
        The cases of one controller run on this many threads, and the controllers' loops
        are built (and compiled, when not cached) on as many.
    progress : callable, optional
        ``progress(k)`` after each controller's ``k = len(cases)`` runs.
    feedforward : str
        The nominal-model feedforward every law gets (:mod:`sim.controllers.model_terms`).
    scenarios : dict, optional
        ``{name: Scenario}`` the ``cases`` are taken from (default: the paper's, or their
        analogues fitted to the arm, :func:`~sim.core.scenarios.cases_for`).
    """
    if scenarios is None:
        scenarios = cases_for(model, sine_start=reading.sine_start)
    timing = loop_timing(settings, hardware)
    chosen = [scenarios[c] for c in cases]
    stream = needs_stream(chosen)
    results = []

    def simulator(name):
        return Simulator(model, design_controller(name, model, reading, timing, feedforward),
                         settings, mode=mode, hardware=hardware, reference_stream=stream)

    if threads > 1 and len(controllers) > 1:  # a loop's C compiles while the next is built
        with ThreadPoolExecutor(max_workers=threads) as pool:
            simulators = list(pool.map(simulator, controllers))
    else:
        simulators = [simulator(name) for name in controllers]
    for name, sim in zip(controllers, simulators):

        def one(scenario):
            sink = None if sinks is None else sinks(scenario, name)
            return sim.simulate(scenario.x0, scenario if stream else reference_input(scenario),
                                save_every=save_every,
                                sink=sink)

        if threads > 1 and len(chosen) > 1:
            with ThreadPoolExecutor(max_workers=threads) as pool:
                trajectories = list(pool.map(one, chosen))
        else:
            trajectories = [one(s) for s in chosen]
        for scenario, traj in zip(chosen, trajectories):
            q_ref = scenario.reference_angles(traj.t) if len(traj.t) else np.empty((0, model.n))
            results.append(RunResult(scenario.name, name, reading.name, sim.backend, traj, q_ref,
                                     traj.metrics))
        if progress is not None:
            progress(len(chosen))
    return results


def run(spec: PaperSpec, out: Path, *, model=None, progress=None, stop_point=None) -> PaperResult:
    """The paper's study of ``spec``: for every reading, every law on every case, each run's
    samples written to ``out/trajectories/`` as they are simulated; returns the result
    (``results.json``'s content, not yet written).

    ``model`` is the loaded ``spec.model`` (loaded here if None); ``progress(k)`` is told
    after each law's ``k`` runs; ``stop_point()``, if given, is called between chunks of
    every run (an output folder's signal check: it raises to end the study there).
    """
    from sim.core.model import load_model

    model = load_model(spec.model) if model is None else model
    readings = [resolve_reading(v) for v in spec.readings]
    settings = spec.settings
    scenarios = (None if spec.scenario_file is None else
                 study_cases(model, scenario_file=spec.scenario_file, duration=spec.duration))
    start = time.perf_counter()
    records, backends = [], set()
    for reading in readings:
        files = {}

        def sinks(scenario, controller, reading=reading):
            name = trajectory_name(scenario.name, controller, reading.name)
            about = trajectory_about(scenario.name, controller, reading.name, model)
            file = TrajectoryFile(Path(out) / name, scenario, model.n,
                                  with_command=not spec.hardware.is_ideal, about=about)
            files[(scenario.name, controller)] = (name, file)

            def sink(*rows):  # chunk by chunk, in the run's thread: a signal ends it here
                if stop_point is not None:
                    stop_point()
                file(*rows)
            return sink

        for result in run_study(model, list(spec.cases), list(spec.controllers), reading,
                                settings, mode=spec.mode, hardware=spec.hardware,
                                save_every=spec.save_every, sinks=sinks, progress=progress,
                                feedforward=spec.feedforward, scenarios=scenarios):
            name, file = files.pop((result.case, result.controller))
            # a run that diverged keeps its samples up to the divergence, and says when
            file.close(None if result.completed else result.metrics.status.diverged_at)
            records.append(run_record(result, name))
            backends.add(result.backend)
    seconds = time.perf_counter() - start
    data = study_results(model, settings, readings, list(spec.cases), list(spec.controllers),
                         records, sorted(backends), hardware=spec.hardware,
                         save_every=spec.save_every, feedforward=spec.feedforward,
                         scenarios=scenarios, scenario_file=spec.scenario_file)
    return PaperResult(spec=spec, data=data, seconds=seconds)

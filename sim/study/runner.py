"""Run the paper's study: every (case, controller) under one reading, with metrics.

Each controller is designed once on the nominal model, compiled once, and run
for all requested cases in one batch. A diverging run keeps its status (controller,
case and time are in :attr:`RunResult.error`); the others are unaffected.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from sim.controllers import registry
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import EngineMode, Simulator
from sim.engine.trajectory import Trajectory
from sim.core.linearisation import operating_point_model
from sim.core.metrics import RunMetrics
from sim.core.scenarios import paper_cases
from sim.study.variants import Variant, resolve_variant

__all__ = ["RunResult", "run_study", "design_controller", "controller_settings"]


@dataclass(frozen=True)
class RunResult:
    """One (case, controller, variant) run and its measures.

    Attributes
    ----------
    backend : {"compiled", "vm"}
        What ran the horizon.
    trajectory : Trajectory
        The run, with its status.
    q_ref : ndarray (N+1, n)
        Reference angles at the sample times (rad).
    metrics : RunMetrics
        Its measures (None when the run diverged).
    """

    case: str
    controller: str
    variant: str
    backend: str
    trajectory: Trajectory
    q_ref: np.ndarray
    metrics: RunMetrics

    @property
    def completed(self) -> bool:
        return self.metrics.completed

    @property
    def error(self) -> str | None:
        """The divergence message, e.g. ``"oismc diverged in case II at t = ... s (...)"``."""
        return None if self.completed else self.metrics.status.message(self.controller, self.case)

    @property
    def mse(self) -> list | None:
        """Per link MSE (rad^2, eq. 33)."""
        return self.metrics.record()["mse"]

    @property
    def eci(self) -> list | None:
        """Per link ECI (N^2 m^2 s, eq. 34)."""
        return self.metrics.record()["eci"]

    @property
    def eci_total(self) -> float | None:
        return self.metrics.record()["eci_total"]

    @property
    def step(self) -> dict | None:
        """``{"link1": StepCharacteristics.as_dict(), ...}`` for the links with a step."""
        return self.metrics.record()["step"]


def design_controller(name: str, model, variant: Variant | None = None, **overrides):
    """Design controller ``name`` on ``model`` under a reading of the paper (default: the
    paper as written, ``resolve_variant("paper")``).

    The settings are the registered dataclass's defaults (the paper's values), then the
    variant's overrides, then ``overrides``; the linear model is the variant's
    linearisation at ``x = 0``.

    Examples
    --------
    >>> from sim.core.model import load_model
    >>> from sim.study.variants import resolve_variant
    >>> model = load_model("arm2")
    >>> lqrt = design_controller("lqrt", model, resolve_variant("paper"))
    >>> lqrt.gains["K"].shape          # u = -K [x; x_e], eq. (22)
    (2, 6)
    >>> design_controller("ismc", model, resolve_variant("paper"), delta=8.0).settings.delta
    8.0
    >>> design_controller("ismc", model).settings == design_controller(
    ...     "ismc", model, resolve_variant("paper")).settings
    True
    """
    variant = resolve_variant("paper") if variant is None else variant
    settings = controller_settings(name, variant, **overrides)
    linear = operating_point_model(model, variant.linearisation)
    return registry()[name].design(settings, model, linear)


def controller_settings(name: str, variant: Variant, **overrides):
    """The settings dataclass of controller ``name`` under ``variant``: its defaults (the
    paper's values), then the variant's overrides, then ``overrides``."""
    return registry()[name].settings(**{**variant.settings_for(name), **overrides})


def run_study(model, cases: list[str], controllers: list[str], variant: Variant,
              settings: SimulationSettings, *, mode: EngineMode = "auto",
              hardware: HardwareProfile | None = None, save_every: int = 1, sinks=None,
              threads: int = 2, progress=None) -> list[RunResult]:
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
        The cases of one controller run on this many threads.
    progress : callable, optional
        ``progress(k)`` after each controller's ``k = len(cases)`` runs.
    """
    scenarios = paper_cases(model.n, sine_start=variant.sine_start)
    chosen = [scenarios[c] for c in cases]
    results = []
    for name in controllers:
        sim = Simulator(model, design_controller(name, model, variant), settings, mode=mode,
                        hardware=hardware)

        def one(scenario):
            sink = None if sinks is None else sinks(scenario, name)
            return sim.simulate(scenario.x0, scenario.reference_vector(), save_every=save_every,
                                sink=sink)

        if threads > 1 and len(chosen) > 1:
            with ThreadPoolExecutor(max_workers=threads) as pool:
                trajectories = list(pool.map(one, chosen))
        else:
            trajectories = [one(s) for s in chosen]
        for scenario, traj in zip(chosen, trajectories):
            q_ref = scenario.reference_angles(traj.t) if len(traj.t) else np.empty((0, model.n))
            results.append(RunResult(scenario.name, name, variant.name, sim.backend, traj, q_ref,
                                     traj.metrics))
        if progress is not None:
            progress(len(chosen))
    return results

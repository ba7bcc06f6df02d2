"""The nine-run study the benchmark times: 3 controllers x 3 cases of the paper.

Each :class:`Run` carries what every method needs: the designed controller
(for the engine), its numbers as a :class:`bench.baselines.laws.Law` (for the
baselines), the initial state and the reference vector.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bench.baselines.laws import Law, law_from_controller
from sim.engine.layout import reference_input

__all__ = ["CONTROLLERS", "CASES", "Run", "Study", "load_study"]

CONTROLLERS = ("ismc", "oismc", "lqrt")
CASES = ("I", "II", "III")


@dataclass(frozen=True)
class Run:
    """One (controller, case) of the study."""

    controller: str
    case: str
    x0: np.ndarray
    r: np.ndarray

    @property
    def label(self) -> str:
        return f"{self.controller}/{self.case}"


@dataclass
class Study:
    """Model, variant, designed controllers and the nine runs.

    Attributes
    ----------
    model : sim.core.model.Model
    variant : sim.studies.common.readings.Variant
    controllers : dict
        Name -> designed controller.
    laws : dict
        Name -> :class:`Law` read from that controller.
    scenarios : dict
        Case name -> :class:`sim.core.scenarios.Scenario`.
    runs : list of Run
        Controllers x cases, in that order.
    """

    model: object
    reading: object
    controllers: dict
    laws: dict
    scenarios: dict
    runs: list

    def law(self, run: Run) -> Law:
        return self.laws[run.controller]


def load_study(model_name: str = "arm2", variant_name: str = "paper") -> Study:
    """Design the three controllers on the nominal model and lay out the nine runs."""
    from sim.core.model import load_model
    from sim.core.scenarios import paper_cases
    from sim.studies.common.readings import resolve_reading
    from sim.studies.common.runs import design_controller

    model = load_model(model_name)
    reading = resolve_reading(variant_name)
    controllers = {name: design_controller(name, model, reading) for name in CONTROLLERS}
    laws = {name: law_from_controller(ctl, model) for name, ctl in controllers.items()}
    scenarios = paper_cases(model.n, sine_start=reading.sine_start)
    runs = [Run(name, case, scenarios[case].x0, reference_input(scenarios[case]))
            for name in CONTROLLERS for case in CASES]
    return Study(model, reading, controllers, laws, scenarios, runs)

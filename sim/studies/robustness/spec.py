"""The robustness study's settings (:class:`RobustnessSpec`), validated on construction."""
from __future__ import annotations

import math
from dataclasses import dataclass

from sim.core.checks import check_choice
from sim.core.scenarios import CASE_NAMES
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import Lanes, SimulationSettings
from sim.studies.common.perturbations import PerturbationSettings
from sim.studies.common.readings import resolve_reading

__all__ = ["RobustnessSpec", "DEFAULT_PHIS"]

#: Boundary layers of the sweep by default (rad/s, the unit of the sliding variable)
DEFAULT_PHIS = (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)


@dataclass(frozen=True)
class RobustnessSpec:
    """The robustness study's settings, and everything a worker needs to rebuild a chunk of
    it (plain, picklable, hashable data).

    ``cases`` and ``controllers`` are what runs (``controllers`` empty: every registered law);
    ``phis`` the boundary layers of the sweep (``sat(s / phi)``, empty to skip it).

    ``scenario_file`` replaces the default cases by a scenario file's (``cases`` then names
    some of its cases). ``feedforward`` is the nominal-model feedforward every law gets
    (:mod:`sim.controllers.model_terms`). ``lanes`` chooses the engine: ``"fast"`` SIMD lanes with vector math (the default),
    ``"exact"`` lanes that equal the scalar engine bit for bit, ``"off"`` one run at a time.
    """

    model: str = "arm2"
    reading: str = "paper"
    dt: float = 1e-4
    duration: float = 10.0
    samples: int = 1000
    seed: int = 0
    perturbation: PerturbationSettings = PerturbationSettings()
    lanes: Lanes = "fast"
    hardware: HardwareProfile = HardwareProfile()
    cases: tuple = CASE_NAMES
    controllers: tuple = ()
    phis: tuple = DEFAULT_PHIS
    feedforward: str = "as-designed"
    scenario_file: str | None = None

    def __post_init__(self):
        if self.samples < 1:
            raise ValueError(f"samples = {self.samples!r} must be >= 1")
        for name in ("cases", "controllers", "phis"):
            object.__setattr__(self, name, tuple(dict.fromkeys(getattr(self, name))))
        bad = [c for c in self.cases if c not in CASE_NAMES] if self.scenario_file is None else []
        if bad or not self.cases:
            raise ValueError(f"cases = {list(self.cases)} must be some of {list(CASE_NAMES)}")
        if any(not (math.isfinite(v) and v > 0) for v in self.phis):
            raise ValueError(f"phis = {list(self.phis)}: every boundary layer must be finite and > 0")
        check_choice("RobustnessSpec", "lanes", self.lanes, Lanes)
        from sim.controllers.spec import FEEDFORWARDS

        if self.feedforward not in FEEDFORWARDS:
            raise ValueError(f"RobustnessSpec feedforward = {self.feedforward!r}: choose from "
                             f"{list(FEEDFORWARDS)}")
        SimulationSettings(dt=self.dt, duration=self.duration)
        resolve_reading(self.reading)

    @property
    def settings(self) -> SimulationSettings:
        return SimulationSettings(dt=self.dt, duration=self.duration)

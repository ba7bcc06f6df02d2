"""The tuning study's settings (:class:`TuningSpec`), validated on construction."""
from __future__ import annotations

from dataclasses import dataclass

from sim.engine.hardware import HardwareProfile
from sim.engine.settings import SimulationSettings
from sim.studies.common.readings import resolve_reading

__all__ = ["TuningSpec", "MAX_POPSIZE", "MAX_SAMPLES", "SEED_MAX"]

#: Largest population per dimension: a generation runs popsize x dimensions plants.
MAX_POPSIZE = 1000
#: Largest robustness check: its plants and their results are held in memory together;
#: the robustness study streams larger ones.
MAX_SAMPLES = 1_000_000
SEED_MAX = 2 ** 32 - 1


@dataclass(frozen=True)
class TuningSpec:
    """What to tune and how hard: OISMC's weights at ISMC's MSE on ``model`` under the reading
    ``reading`` (the paper's question, ``controller`` None), or the design of the law
    ``controller`` at its default design's MSE, within ``mse_tolerance`` (a fraction)
    (:mod:`sim.studies.tuning.law_problem`). ``scenario_file`` replaces the default cases by
    a scenario file's.

    ``maxiter`` generations of ``popsize`` candidates per dimension (SciPy's differential
    evolution, seeded by ``seed``), each run on every case for ``duration`` s at ``dt``;
    then ``samples`` perturbed plants (0 to skip) check the tuned weights.
    """

    model: str = "arm2"
    reading: str = "paper"
    seed: int = 0
    maxiter: int = 40
    popsize: int = 8
    dt: float = 1e-4
    duration: float = 10.0
    samples: int = 100
    hardware: HardwareProfile = HardwareProfile()
    controller: str | None = None
    mse_tolerance: float = 0.05
    scenario_file: str | None = None

    def __post_init__(self):
        for name, low, high in (("seed", 0, SEED_MAX), ("maxiter", 1, 2 ** 53),
                                ("popsize", 1, MAX_POPSIZE), ("samples", 0, MAX_SAMPLES)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ValueError(f"TuningSpec {name} = {value!r} must be a whole number from "
                                 f"{low} to {high}")
        SimulationSettings(dt=self.dt, duration=self.duration)
        resolve_reading(self.reading)
        if not (isinstance(self.mse_tolerance, (int, float)) and 0 <= self.mse_tolerance <= 10):
            raise ValueError(f"TuningSpec mse_tolerance = {self.mse_tolerance!r} must be a "
                             "number from 0 to 10")
        if self.controller is not None:
            from sim.controllers import names

            if self.controller not in names():
                raise ValueError(f"TuningSpec controller = {self.controller!r}: choose from "
                                 f"{names()}")

    @property
    def settings(self) -> SimulationSettings:
        return SimulationSettings(dt=self.dt, duration=self.duration)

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
    """What to tune and how hard: OISMC's weights on ``model`` under the reading ``reading``.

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

    def __post_init__(self):
        for name, low, high in (("seed", 0, SEED_MAX), ("maxiter", 1, 2 ** 53),
                                ("popsize", 1, MAX_POPSIZE), ("samples", 0, MAX_SAMPLES)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ValueError(f"TuningSpec {name} = {value!r} must be a whole number from "
                                 f"{low} to {high}")
        SimulationSettings(dt=self.dt, duration=self.duration)
        resolve_reading(self.reading)

    @property
    def settings(self) -> SimulationSettings:
        return SimulationSettings(dt=self.dt, duration=self.duration)

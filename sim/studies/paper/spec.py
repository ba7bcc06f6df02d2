"""The paper study's settings (:class:`PaperSpec`), validated on construction."""
from __future__ import annotations

from dataclasses import dataclass

from armctl.base.words import listing
from sim.core.scenarios import CASE_NAMES
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import ENGINE_MODES
from sim.studies.common.readings import resolve_reading

__all__ = ["PaperSpec"]


@dataclass(frozen=True)
class PaperSpec:
    """What ``armctl compare`` runs: every law of ``controllers`` on every case of ``cases``
    under each reading of ``readings`` (the first is the primary one), on ``model``.

    Attributes
    ----------
    model : str
        A generated model's name or folder.
    cases, controllers, readings : tuple of str
        Case names (``"I"``...), registered laws, readings of the paper (names, or names
        joined by ``+``).
    dt, duration : float
        Control and RK4 step, and horizon (s).
    hardware : HardwareProfile
        Actuator, friction, sampling and sensor effects (the ideal loop by default).
    save_every : int
        Keep every ``save_every``-th sample in the trajectory files (measures use every step).
    mode : {"auto", "vm"}
        The engine (:class:`sim.engine.simulator.Simulator`).
    feedforward : {"as-designed", "gravity", "inverse-dynamics"}
        The nominal-model feedforward every law gets (:mod:`sim.controllers.model_terms`).
    scenario_file : str, optional
        A scenario file (:mod:`sim.core.scenario_file`) whose cases replace the paper's;
        ``cases`` then names some of its cases.
    """

    model: str = "arm2"
    cases: tuple = CASE_NAMES
    controllers: tuple = ("ismc", "oismc", "lqrt")
    readings: tuple = ("paper",)
    dt: float = 1e-4
    duration: float = 10.0
    hardware: HardwareProfile = HardwareProfile()
    save_every: int = 1
    mode: str = "auto"
    feedforward: str = "as-designed"
    scenario_file: str | None = None

    def __post_init__(self):
        for name in ("cases", "controllers", "readings"):
            object.__setattr__(self, name, tuple(dict.fromkeys(getattr(self, name))))
            if not getattr(self, name):
                raise ValueError(f"PaperSpec {name} must not be empty")
        bad = [c for c in self.cases if c not in CASE_NAMES]
        if bad and self.scenario_file is None:
            raise ValueError(f"PaperSpec cases {bad}: choose from {listing(CASE_NAMES)}")
        for v in self.readings:
            resolve_reading(v)
        if isinstance(self.save_every, bool) or not (isinstance(self.save_every, int)
                                                     and self.save_every >= 1):
            raise ValueError(f"PaperSpec save_every = {self.save_every!r} must be a whole number >= 1")
        from sim.controllers.spec import FEEDFORWARDS

        if self.feedforward not in FEEDFORWARDS:
            raise ValueError(f"PaperSpec feedforward = {self.feedforward!r}: choose from "
                             f"{list(FEEDFORWARDS)}")
        if self.mode not in ENGINE_MODES:
            raise ValueError(f"PaperSpec mode = {self.mode!r}: choose from {listing(ENGINE_MODES)}")
        SimulationSettings(dt=self.dt, duration=self.duration)

    @property
    def settings(self) -> SimulationSettings:
        return SimulationSettings(dt=self.dt, duration=self.duration)

    @property
    def runs(self) -> int:
        """Runs of the study: readings x cases x laws."""
        return len(self.readings) * len(self.cases) * len(self.controllers)

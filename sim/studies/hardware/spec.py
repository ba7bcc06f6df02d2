"""What the hardware study runs: its conditions, sweeps and settings (plain data).

Kept apart from :mod:`sim.studies.hardware.run` so that ``python -m sim.hardware --help``
builds its options from these defaults without importing the engine.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from armctl.base.words import listing
from sim.controllers import names
from sim.core.checks import check_choice, check_nonnegative, check_positive
from sim.core.scenarios import CASE_NAMES
from sim.engine.hardware import PROFILES_DIR, HardwareProfile
from sim.engine.settings import Lanes, SimulationSettings

__all__ = ["Condition", "Sweeps", "HardwareStudySpec", "FACTORS", "DEFAULT_PROFILES",
           "BOUNDARY_LAYER"]

#: The profiles compared with the ideal loop by default (shipped with the package).
DEFAULT_PROFILES = (PROFILES_DIR / "lab_2dof.toml", PROFILES_DIR / "strict.toml")
#: Name of the reading with boundary layers.
BOUNDARY_LAYER = "boundary-layer"

#: Each swept factor: its title and the unit of its points.
FACTORS = {"torque_limit": ("torque limit", "x tau_G per joint"),
           "period": ("control period", "ms"),
           "delay": ("delay", "control periods"),
           "encoder": ("encoder resolution", "bits per revolution"),
           "friction": ("joint friction", "x the lab profile's")}


@dataclass(frozen=True)
class Condition:
    """One hardware setting under which every law runs every case.

    Attributes
    ----------
    factor : str
        ``"profile"`` (ideal or a whole profile) or a key of :data:`FACTORS`.
    label : str
        The point as printed (``"2 ms"``, ``"1.5x"``, ``"lab_2dof"``).
    value : float or None
        The swept value in the factor's unit (None for a sweep's reference point).
    profile : HardwareProfile
    """

    factor: str
    label: str
    value: float | None
    profile: HardwareProfile


@dataclass(frozen=True)
class Sweeps:
    """The points of each one-factor sweep (an empty tuple skips that sweep).

    Attributes
    ----------
    torque_factors : tuple of float
        Torque limits as multiples of the gravity-holding torque per joint, > 0 (the point
        "none" is always first).
    periods : tuple of float
        Control periods (s), > 0, whole multiples of the step.
    delays : tuple of int
        Delays in control periods, >= 0.
    encoder_bits : tuple of int
        Encoder resolutions, ``2^bits`` counts per revolution, 1..52 (the point "exact" is
        always first).
    friction_factors : tuple of float
        Multiples of the lab profile's friction, >= 0.
    """

    torque_factors: tuple = (3.0, 2.0, 1.5, 1.25, 1.1)
    periods: tuple = (1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2)
    delays: tuple = (0, 1, 2, 3)
    encoder_bits: tuple = (10, 12, 14, 16, 18, 20)
    friction_factors: tuple = (0.0, 0.5, 1.0, 1.5, 2.0)

    def __post_init__(self):
        check_positive("Sweeps", **{f"torque_factors[{i}]": v for i, v in enumerate(self.torque_factors)})
        check_positive("Sweeps", **{f"periods[{i}]": v for i, v in enumerate(self.periods)})
        check_nonnegative("Sweeps", **{f"friction_factors[{i}]": v
                                       for i, v in enumerate(self.friction_factors)})
        for name, values, low, high in (("delays", self.delays, 0, math.inf),
                                        ("encoder_bits", self.encoder_bits, 1, 52)):
            for v in values:
                if not (isinstance(v, int) and not isinstance(v, bool) and low <= v <= high):
                    raise ValueError(f"Sweeps.{name} = {values!r} must hold whole numbers in "
                                     f"[{low}, {high}]")

    @property
    def longest_delay(self) -> int:
        return max(self.delays, default=0)


@dataclass(frozen=True)
class HardwareStudySpec:
    """What the hardware study runs (:func:`sim.studies.hardware.run.run`).

    Attributes
    ----------
    model : str
        The generated model (a name or a folder path).
    dt, duration : float
        Plant step and horizon (s).
    cases, controllers : tuple of str
        Cases (``"I"``..) and registered controller names.
    profiles : tuple of HardwareProfile
        Whole profiles to compare with the ideal loop; the first is the lab profile that
        companions of the sweeps come from.
    sweeps : Sweeps
    boundary_layer : float
        ``phi`` of the boundary-layer laws (0: no such laws).
    phis : tuple of float
        Widths of the boundary-layer sweep, run in the ideal loop and under the lab profile
        (empty: no sweep).
    lanes : {"exact", "fast", "off"}
        SIMD lanes equal to the scalar engine bit for bit, lanes with vector math, or one
        run at a time.
    threads : int
    scenario_file : str, optional
        A scenario file whose cases replace the default ones (``cases`` names some of them).
    """

    cases: tuple = CASE_NAMES
    controllers: tuple = ()
    profiles: tuple = ()
    sweeps: Sweeps = Sweeps()
    model: str = "arm2"
    dt: float = 1e-4
    duration: float = 10.0
    boundary_layer: float = 0.01
    phis: tuple = (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)
    lanes: Lanes = "exact"
    threads: int = 2
    scenario_file: str | None = None

    def __post_init__(self):
        unknown = [c for c in self.cases if c not in CASE_NAMES] if self.scenario_file is None else []
        if unknown or not self.cases:
            raise ValueError(f"HardwareStudySpec.cases = {self.cases!r}; choose from {listing(CASE_NAMES)}")
        known = names()
        if not self.controllers or any(c not in known for c in self.controllers):
            raise ValueError(f"HardwareStudySpec.controllers = {self.controllers!r}; choose from "
                             f"{known}")
        check_nonnegative("HardwareStudySpec", boundary_layer=self.boundary_layer)
        check_positive("HardwareStudySpec", **{f"phis[{i}]": v for i, v in enumerate(self.phis)})
        check_choice("HardwareStudySpec", "lanes", self.lanes, Lanes)
        if not (isinstance(self.threads, int) and self.threads >= 1):
            raise ValueError(f"HardwareStudySpec.threads = {self.threads!r} must be >= 1")
        SimulationSettings(dt=self.dt, duration=self.duration)

    @property
    def settings(self) -> SimulationSettings:
        """The run settings, ``SimulationSettings(dt, duration)``."""
        return SimulationSettings(dt=self.dt, duration=self.duration)

    @property
    def lab(self) -> HardwareProfile:
        """The profile the sweeps take their companions from (ideal without profiles)."""
        return self.profiles[0] if self.profiles else HardwareProfile()

    def batch(self) -> dict:
        """Keywords of :func:`~sim.engine.batch.run_batch`."""
        return {"lanes": self.lanes != "off", "math": "fast" if self.lanes == "off" else self.lanes,
                "threads": self.threads}

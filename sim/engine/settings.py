"""Settings of one simulation: control step, horizon and divergence bound."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from sim.core.checks import is_number, whole_multiple

__all__ = ["SimulationSettings", "MAX_STEPS", "Lanes"]

#: How a batch of runs goes through the engine: SIMD lanes with vector math (``"fast"``),
#: lanes equal to the scalar engine bit for bit (``"exact"``), or one run at a time
#: (``"off"``); see :func:`sim.engine.batch.run_batch`.
Lanes = Literal["fast", "exact", "off"]

#: The step counter travels as a double in the carried state: exact up to 2**53.
MAX_STEPS = 2 ** 53


@dataclass(frozen=True)
class SimulationSettings:
    """Control step and horizon.

    Attributes
    ----------
    dt : float
        Control sampling period and RK4 step (s), paper: 0.1 ms.
    duration : float
        Simulated time (s), a whole multiple of ``dt``.
    divergence_bound : float
        A run counts as diverged once any |q_i| (rad) or |dq_i| (rad/s)
        exceeds this bound or becomes non-finite.
    """

    dt: float = 1e-4
    duration: float = 10.0
    divergence_bound: float = 100.0

    def __post_init__(self):
        for name in ("dt", "duration", "divergence_bound"):
            value = getattr(self, name)
            if not (is_number(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        if self.dt > self.duration:
            raise ValueError(f"dt = {self.dt!r} s must not exceed duration = {self.duration!r} s")
        steps = self.duration / self.dt
        if not steps <= MAX_STEPS:
            raise ValueError(f"duration / dt = {steps:.4g} steps; the engine counts at most "
                             f"{MAX_STEPS} (2**53) steps")
        if whole_multiple(self.duration, self.dt) is None:
            raise ValueError(f"duration = {self.duration!r} s must be a whole multiple of "
                             f"dt = {self.dt!r} s")

    @property
    def steps(self) -> int:
        """Number of control steps ``N``."""
        return int(round(self.duration / self.dt))

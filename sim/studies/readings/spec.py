"""What the reading search combines: gravity conventions, readings, horizons (plain data).

Kept apart from :mod:`sim.studies.readings.run` (the search) so that ``python -m sim.readings
--help`` builds its options without importing the engine.
"""
from __future__ import annotations

from dataclasses import dataclass

from armctl.base.words import listing
from sim.core.checks import check_positive, whole_multiple
from sim.studies.common.readings import READINGS

__all__ = ["Gravity", "GRAVITY", "SEARCH_READINGS", "DEFAULT_HORIZONS", "SearchSettings"]


@dataclass(frozen=True)
class Gravity:
    """A gravity convention: which generated model, and whether gravity is switched off.

    ``model_suffix`` is appended to the base model's folder name (``arm2`` ->
    ``arm2_hanging``); ``zero`` sets every parameter of kind ``"gravity"`` to 0.
    """

    name: str
    description: str
    model_suffix: str = ""
    zero: bool = False


GRAVITY: dict[str, Gravity] = {g.name: g for g in [
    Gravity("as-printed", "q1 from the horizontal, G ~ cos q1 (Appendix I)"),
    Gravity("hanging", "q1 from the hanging vertical (x = 0 hangs, stable)", "_hanging"),
    Gravity("upright", "q1 from the upright vertical (x = 0 stands, unstable)", "_upright"),
    Gravity("no-gravity", "g = 0", zero=True),
]}

#: The paper's ambiguities the search combines (see docs/interpretation.md).
SEARCH_READINGS = ("ismc-inertia", "ismc-zero-start", "sine-start-zero", "oismc-compensated",
                   "appendix-ii")
DEFAULT_HORIZONS = tuple(float(t) for t in range(10, 81, 5))


@dataclass(frozen=True)
class SearchSettings:
    """What the search combines.

    Attributes
    ----------
    horizons : tuple of float
        Horizons (s), each a whole multiple of ``dt``; the longest is simulated.
    dt : float
        Control and RK4 step (s).
    controllers : tuple of str
    gravity : tuple of str
        Keys of :data:`GRAVITY`.
    readings : tuple of str
        Keys of :data:`sim.studies.common.readings.READINGS` to combine.
    top : int
        How many closest readings per controller to keep.
    model : str
        The generated model of the paper's convention (its ``_hanging`` and ``_upright``
        siblings give the other conventions).
    mode : {"auto", "vm"}
        The engine: compiled C where a compiler exists, or CasADi's VM.
    """

    horizons: tuple = DEFAULT_HORIZONS
    dt: float = 1e-4
    controllers: tuple = ("ismc", "oismc", "lqrt")
    gravity: tuple = tuple(GRAVITY)
    readings: tuple = SEARCH_READINGS
    top: int = 10
    model: str = "arm2"
    mode: str = "auto"

    def __post_init__(self):
        check_positive("SearchSettings", dt=self.dt, top=self.top)
        if not self.horizons:
            raise ValueError("SearchSettings.horizons must not be empty")
        for h in self.horizons:
            check_positive("SearchSettings", horizon=h)
            if whole_multiple(h, self.dt) is None:
                raise ValueError(f"SearchSettings.horizons: {h!r} s is not a whole multiple of "
                                 f"dt = {self.dt:g} s")
        for name in self.gravity:
            if name not in GRAVITY:
                raise ValueError(f"SearchSettings.gravity = {name!r}; choose from {listing(GRAVITY)}")
        for name in self.readings:
            if name not in READINGS or name == "paper":
                raise ValueError(f"SearchSettings.readings = {name!r}; choose from "
                                 f"{listing(sorted(set(READINGS) - {'paper'}))}")

    @property
    def longest(self) -> float:
        return max(self.horizons)

"""The registry entry of a controller module (no CasADi needed to read it)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

__all__ = ["ControllerSpec", "FEEDFORWARDS"]

#: The nominal-model feedforwards a study can give every law
#: (:mod:`sim.controllers.model_terms`); read without CasADi, for command-line help.
FEEDFORWARDS = ("as-designed", "gravity", "inverse-dynamics")


@dataclass(frozen=True)
class ControllerSpec:
    """Registry entry of one controller module: everything the tree knows of it.

    Attributes
    ----------
    name : str
        Command-line name (``--controller NAME``) and key in results.
    title : str
        Name in tables and figure legends.
    settings : type
        Frozen dataclass of the law's settings; its defaults are the paper's values.
    design : callable
        ``design(settings, model, linear) -> Controller``; ``linear`` is the
        :class:`sim.core.linearisation.LinearModel` at the design operating point.
    color : str, optional
        Matplotlib colour of the controller in figures (default: from the colour cycle).
    order : int
        Position in listings; the paper's controllers come first (0, 1, 2), others after,
        alphabetically.
    arm_design : callable, optional
        ``arm_design(model, timing) -> dict``: the settings (overrides of the defaults) of the
        law's design for an arm other than the paper's, for a law evaluated with ``timing``
        (a :class:`sim.controllers.arm_design.LoopTiming`); None when the defaults already fit
        any arm.
    tunable : callable, optional
        ``tunable(settings) -> {field: (low, high)}``: the settings fields ``armctl tune
        --controller NAME`` may scale, each by a factor ``10^x`` with ``low <= x <= high``
        (:mod:`sim.studies.tuning.law_problem`); None for a law with nothing to tune.
    paper : bool
        Whether the law is one of the paper's (ISMC, OISMC, LQRT): the laws of the study the
        paper reports, as opposed to the baselines and extensions added beside them
        (:func:`sim.controllers.paper_names`).
    """

    name: str
    title: str
    settings: type
    design: Callable[..., Any]
    color: str | None = None
    order: int = 100
    paper: bool = False
    arm_design: Callable[..., dict] | None = None
    tunable: Callable[..., dict] | None = None

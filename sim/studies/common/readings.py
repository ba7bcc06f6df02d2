"""Readings of the paper: named sets of choices where the text is ambiguous.

``paper`` is the text as written (docs/interpretation.md gives the evidence for
each choice). Each other reading changes one choice; ``a+b`` combines
readings. A reading sets controller settings, the linear design model, and the
start of the links that follow a sine.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from armctl.base.words import listing
from sim.core.checks import check_choice
from sim.core.linearisation import Linearisation

__all__ = ["Reading", "READINGS", "resolve_reading"]


#: Whose designs the laws take: the paper's on its arm and per-arm elsewhere, or the paper's.
Design = Literal["auto", "paper"]


@dataclass(frozen=True)
class Reading:
    """One reading.

    Attributes
    ----------
    name : str
    description : str
    settings : dict
        Per controller name, keyword overrides of its settings dataclass.
    linearisation : {"exact", "appendix-ii"}
        Design model of LQRT and OISMC.
    sine_start : float
        Initial angle (rad) of the links that follow the sine.
    design : {"auto", "paper"}
        ``"auto"``: the paper's designs on the paper's arm and each law's per-arm design
        (``SPEC.arm_design``, :mod:`sim.controllers.arm_design`) on any other; ``"paper"``:
        the paper's gains and weights as printed on every arm.
    """

    name: str
    description: str
    settings: dict = field(default_factory=dict)
    linearisation: Linearisation = "exact"
    sine_start: float = math.pi / 2
    design: Design = "auto"

    def __post_init__(self):
        check_choice("Reading", "linearisation", self.linearisation, Linearisation)
        check_choice("Reading", "design", self.design, Design)
        if not math.isfinite(self.sine_start):
            raise ValueError(f"Reading.sine_start = {self.sine_start!r} must be finite")

    def settings_for(self, controller: str) -> dict:
        return dict(self.settings.get(controller, {}))


READINGS: dict[str, Reading] = {v.name: v for v in [
    Reading("paper", "the text as written: ISMC switching delta sign(s) with s(0) = alpha1 e(0); "
            "LQRT/OISMC on the exact Jacobians at x = 0; OISMC with e = x - x_r and no gravity "
            "term; sine links start at pi/2"),
    Reading("ismc-inertia", "ISMC switching torque M(q) delta sign(s), as the proof (18) assumes",
            settings={"ismc": {"switching_scale": "inertia"}}),
    Reading("ismc-zero-start", "ISMC surface minus s(0), so s(0) = 0 (no reaching phase)",
            settings={"ismc": {"surface": "zero-start"}}),
    Reading("oismc-compensated", "OISMC plus the nominal V(q, dq) + G(q)",
            settings={"oismc": {"compensation": "gravity-coriolis"}}),
    Reading("oismc-eq9-sign", "OISMC with e = x_r - x of eq. (9) in eqs. (24)-(27) (positive feedback)",
            settings={"oismc": {"error_sign": "reference-minus-state"}}),
    Reading("appendix-ii", "LQRT and OISMC designed on Appendix II's printed A",
            linearisation="appendix-ii"),
    Reading("sine-start-zero", "links that follow the sine start at 0 rad, on their reference",
            sine_start=0.0),
    Reading("ismc-boundary-layer", "ISMC with sat(s/0.01) instead of sign(s) (chattering mitigation)",
            settings={"ismc": {"boundary_layer": 0.01}}),
    Reading("oismc-boundary-layer", "OISMC with sat(s/0.01) instead of sign(s) (chattering mitigation)",
            settings={"oismc": {"boundary_layer": 0.01}}),
    Reading("paper-gains", "the paper's gains and weights as printed on any arm (on an arm other "
            "than the paper's the default is each law's per-arm design)", design="paper"),
]}


def resolve_reading(name: str) -> Reading:
    """A registered reading, or ``a+b+...`` merged left to right.

    Raises ValueError naming the unknown part and listing the choices.
    """
    parts = name.split("+")
    for part in parts:
        if part not in READINGS:
            raise ValueError(f"unknown reading {part!r}; choose from {listing(sorted(READINGS))} "
                             "(or join them with '+')")
    if len(parts) == 1:
        return READINGS[name]
    settings: dict = {}
    linearisation, sine_start, design = "exact", math.pi / 2, "auto"
    for part in parts:
        v = READINGS[part]
        if v.design != "auto":
            design = v.design
        for ctl, overrides in v.settings.items():
            settings.setdefault(ctl, {}).update(overrides)
        if v.linearisation != "exact":
            linearisation = v.linearisation
        if v.sine_start != math.pi / 2:
            sine_start = v.sine_start
    return Reading(name, "; ".join(READINGS[p].description for p in parts), settings,
                   linearisation, sine_start, design)

"""Readings of the paper: named sets of choices where the text is ambiguous.

``paper`` is the text as written (docs/interpretation.md gives the evidence for
each choice). The other variants each change one reading; ``a+b`` combines
variants. A variant sets controller settings, the linear design model, and the
start of the links that follow a sine.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from sim.core.checks import check_choice
from sim.core.linearisation import Linearisation

__all__ = ["Variant", "VARIANTS", "resolve_variant"]


@dataclass(frozen=True)
class Variant:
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
    """

    name: str
    description: str
    settings: dict = field(default_factory=dict)
    linearisation: Linearisation = "exact"
    sine_start: float = math.pi / 2

    def __post_init__(self):
        check_choice("Variant", "linearisation", self.linearisation, Linearisation)
        if not math.isfinite(self.sine_start):
            raise ValueError(f"Variant.sine_start = {self.sine_start!r} must be finite")

    def settings_for(self, controller: str) -> dict:
        return dict(self.settings.get(controller, {}))


VARIANTS: dict[str, Variant] = {v.name: v for v in [
    Variant("paper", "the text as written: ISMC switching delta sign(s) with s(0) = alpha1 e(0); "
            "LQRT/OISMC on the exact Jacobians at x = 0; OISMC with e = x - x_r and no gravity "
            "term; sine links start at pi/2"),
    Variant("ismc-inertia", "ISMC switching torque M(q) delta sign(s), as the proof (18) assumes",
            settings={"ismc": {"switching_scale": "inertia"}}),
    Variant("ismc-zero-start", "ISMC surface minus s(0), so s(0) = 0 (no reaching phase)",
            settings={"ismc": {"surface": "zero-start"}}),
    Variant("oismc-compensated", "OISMC plus the nominal V(q, dq) + G(q)",
            settings={"oismc": {"compensation": "gravity-coriolis"}}),
    Variant("oismc-eq9-sign", "OISMC with e = x_r - x of eq. (9) in eqs. (24)-(27) (positive feedback)",
            settings={"oismc": {"error_sign": "reference-minus-state"}}),
    Variant("appendix-ii", "LQRT and OISMC designed on Appendix II's printed A",
            linearisation="appendix-ii"),
    Variant("sine-start-zero", "links that follow the sine start at 0 rad, on their reference",
            sine_start=0.0),
    Variant("ismc-boundary-layer", "ISMC with sat(s/0.01) instead of sign(s) (chattering mitigation)",
            settings={"ismc": {"boundary_layer": 0.01}}),
    Variant("oismc-boundary-layer", "OISMC with sat(s/0.01) instead of sign(s) (chattering mitigation)",
            settings={"oismc": {"boundary_layer": 0.01}}),
]}


def resolve_variant(name: str) -> Variant:
    """A registered variant, or ``a+b+...`` merged left to right.

    Raises ValueError naming the unknown part and listing the choices.
    """
    parts = name.split("+")
    for part in parts:
        if part not in VARIANTS:
            raise ValueError(f"unknown variant {part!r}; choose from {sorted(VARIANTS)} "
                             "(or join them with '+')")
    if len(parts) == 1:
        return VARIANTS[name]
    settings: dict = {}
    linearisation, sine_start = "exact", math.pi / 2
    for part in parts:
        v = VARIANTS[part]
        for ctl, overrides in v.settings.items():
            settings.setdefault(ctl, {}).update(overrides)
        if v.linearisation != "exact":
            linearisation = v.linearisation
        if v.sine_start != math.pi / 2:
            sine_start = v.sine_start
    return Variant(name, "; ".join(VARIANTS[p].description for p in parts), settings,
                   linearisation, sine_start)

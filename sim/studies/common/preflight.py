"""The stability check of every law a study will run, before anything compiles.

Each law is designed as the study designs it (:func:`~sim.studies.common.runs.design_controller`)
and checked about its design point (the arm's design pose for a per-arm design, 0 for the
paper's) by :func:`sim.engine.stability.check_stability`.
"""
from __future__ import annotations

import numpy as np

from sim.core.scenarios import design_pose
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import SimulationSettings
from sim.engine.stability import StabilityReport, check_stability
from sim.studies.common.readings import Reading
from sim.studies.common.runs import design_controller, loop_timing, per_arm

__all__ = ["check_laws", "format_checks", "law_designs", "format_designs"]


def check_laws(model, controllers, reading: Reading, settings: SimulationSettings,
               hardware: HardwareProfile | None = None,
               feedforward: str = "as-designed") -> list[StabilityReport]:
    """One :class:`~sim.engine.stability.StabilityReport` per law of ``controllers``, each
    designed for the loop the study runs (its timing and ``feedforward``)."""
    q = design_pose(model) if per_arm(model, reading) else np.zeros(model.n)
    timing = loop_timing(settings, hardware)
    return [check_stability(model, design_controller(c, model, reading, timing, feedforward),
                            settings, hardware, q=q) for c in controllers]


def _verdict(r: StabilityReport) -> str:
    if r.will_blow_up:
        return "REFUSED: the step makes it unstable"
    if r.sampling_unstable:
        return "unstable as sampled (reported)"
    if not r.continuous_stable:
        return "unstable in continuous time (the design)"
    return "stable"


def format_checks(reports: list[StabilityReport], model: str) -> str:
    """The reports as a table: each law's fastest pole, |lambda| dt, the step's (or the
    sampled loop's) spectral radius, the largest stable step and the verdict."""
    from sim.studies.common.tables import grid

    rows = [[r.controller, f"{r.fastest:.4g}", f"{r.poles.real.max():.3g}" if r.poles.size else "-",
             f"{r.fastest * r.dt:.3g}", f"{r.step_radius:.6f}",
             f"{r.largest_stable_dt:.3g}", _verdict(r)] for r in reports]
    header = ["law", "fastest |lambda| (1/s)", "max Re (1/s)", "|lambda| dt", "radius",
              "largest stable dt (s)", "verdict"]
    first = reports[0] if reports else None
    where = "" if first is None else (
        f" at dt = {first.dt:g} s" + (f", sampled at {first.period:g} s" if first.period else "")
        + (f", delay {first.delay}" if first.delay else ""))
    notes = sorted({f"{r.controller}: {n}" for r in reports for n in r.notes})
    text = f"Stability of the closed loops on {model}{where} (linearised at the design pose)\n"
    text += grid(header, rows)
    return text + ("\n" + "\n".join(notes) if notes else "")


def law_designs(model, controllers, reading: Reading, settings: SimulationSettings,
                hardware: HardwareProfile | None = None) -> dict[str, dict]:
    """``{law: {field: value}}``: the settings each law's design takes on ``model`` for the
    loop the study runs, where they differ from the law's defaults (the paper's values); on
    the paper's arm under its own readings, only what the reading changes."""
    import dataclasses

    from sim.controllers import registry
    from sim.studies.common.runs import controller_settings

    timing = loop_timing(settings, hardware)
    out = {}
    for name in controllers:
        chosen = controller_settings(name, reading, model if per_arm(model, reading) else None,
                                     timing)
        default = registry()[name].settings()
        out[name] = {f.name: _plain(getattr(chosen, f.name)) for f in dataclasses.fields(chosen)
                     if getattr(chosen, f.name) != getattr(default, f.name)}
    return out


def _plain(value):
    """A settings value as JSON holds it (a tuple as a list)."""
    return list(value) if isinstance(value, tuple) else value


def _short(value) -> str:
    """A setting as the tables print numbers (:func:`~sim.studies.common.tables.num`); a
    per-joint value by its first four."""
    from sim.studies.common.tables import num

    if isinstance(value, list):
        shown = ", ".join(num(v) for v in value[:4])
        return f"[{shown}{', ...' if len(value) > 4 else ''}]"
    return num(value) if isinstance(value, float) else str(value)


def format_designs(designs: dict[str, dict]) -> str:
    """One line per law: ``law: field = value, ...`` (its defaults, if nothing differs)."""
    lines = ["Designs (the settings that differ from each law's defaults, the paper's values):"]
    for name, fields in designs.items():
        text = ", ".join(f"{k} = {_short(v)}" for k, v in fields.items()) or "its defaults"
        lines.append(f"  {name}: {text}")
    return "\n".join(lines)

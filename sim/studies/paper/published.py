"""The paper's published numbers (Table 2, Appendices III-IV) and distances to them.

Every quantity has a resolution floor (:func:`resolution_floors`): a value below it
is not resolved, and both ours and the paper's are read as ``max(value, floor)``
before they are compared. A near-zero of ours (an overshoot of 0.0014 %, an e_ss
of 3e-9 rad) then counts as the paper's printed 0 does, and the distance no longer
depends on digits that neither side resolves.
"""
from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["paper_tables", "paper_values", "reproduced_values", "distance_to_paper",
           "RESOLUTION", "resolution_floors", "resolved"]

_DATA = Path(__file__).resolve().parent / "data" / "paper_tables.json"

#: Resolution floor of each quantity in its unit (times: the control step, see
#: :func:`resolution_floors`). Overshoot and undershoot: 0.1 % of the step (0.8 mrad).
#: e_ss: 1e-4 rad, the paper's printed resolution (Table 2 gives it to four decimals,
#: so its 0 means < 5e-5 rad) and the 0.1 mrad it calls a small increment. MSE: the
#: square of that angle, 1e-8 rad^2. ECI: 0.01 N^2 m^2 s, the finest digit of Appendix IV.
RESOLUTION = {"overshoot": 0.1, "undershoot": 0.1, "steady_state_error": 1e-4,
              "mse": 1e-8, "eci": 1e-2}
TIMES = ("rise_time", "settling_time")


def resolution_floors(dt: float) -> dict[str, float]:
    """:data:`RESOLUTION` plus the step times' floor, the control step ``dt`` (s)."""
    return {**RESOLUTION, **{key: float(dt) for key in TIMES}}


def resolved(value: float, quantity: str, dt: float) -> float:
    """``max(value, floor)`` of ``quantity`` (a key of :func:`resolution_floors`)."""
    return max(float(value), resolution_floors(dt)[quantity])


@lru_cache(maxsize=1)
def _load() -> str:
    return _DATA.read_text()


def paper_tables() -> dict:
    """A fresh copy of ``sim/studies/paper/data/paper_tables.json``."""
    return json.loads(_load())


def _flatten(step: dict, mse: dict, eci: dict, controller: str) -> dict:
    out = {}
    for case, links in step.items():
        for link, per_ctl in links.items():
            for key, value in (per_ctl.get(controller) or {}).items():
                out[("step", case, link, key)] = value
    for family, table in (("mse", mse), ("eci", eci)):
        for case, per_ctl in table.items():
            for i, value in enumerate(per_ctl.get(controller) or []):
                out[(family, case, f"link{i + 1}", family)] = value
    return out


def paper_values(controller: str) -> dict:
    """``{(family, case, link, quantity): value}`` of the paper for one controller."""
    t = paper_tables()
    return _flatten(t["step"], t["mse"], t["eci"], controller)


def reproduced_values(runs: list[dict], controller: str, reading: str) -> dict:
    """The same keys as :func:`paper_values`, from ``results.json`` runs."""
    step, mse, eci = {}, {}, {}
    for r in runs:
        if r["controller"] != controller or r["variant"] != reading or r.get("error"):
            continue
        mse.setdefault(r["case"], {})[controller] = r["mse"]
        eci.setdefault(r["case"], {})[controller] = r["eci"]
        for link, values in r["step"].items():
            step.setdefault(r["case"], {}).setdefault(link, {})[controller] = values
    return _flatten(step, mse, eci, controller)


def distance_to_paper(runs: list[dict], controller: str, reading: str, *, dt: float,
                      horizon: float) -> dict:
    """How far a reading is from the paper: the median of ``|log10(ours / paper)|`` over
    every value both report, per family (step, MSE, ECI) and overall.

    Both values are first raised to the quantity's resolution floor
    (:func:`resolution_floors` at the control step ``dt``), so zeros and unresolved
    near-zeros compare as equal. A step time of ours that is undefined within the
    ``horizon`` (never rises or settles; the paper's times are all defined) is scored
    as ``horizon``: the true time is later, so the term, and the median, are lower
    bounds. Values of runs that diverged or were not run are left out.

    Returns ``{"compared": int, "censored": int, "median_log10": {family: x, "all": x},
    "worst_family": x, "factor": 10**all}``; ``censored`` counts the undefined times
    scored as ``horizon``; ``worst_family`` is the largest family median (a reading that
    matched the paper would have every family close, not only half of all values);
    ``median_log10`` is None for a family with nothing to compare.
    """
    floors = resolution_floors(dt)
    paper = paper_values(controller)
    ours = reproduced_values(runs, controller, reading)
    logs: dict[str, list[float]] = {"step": [], "mse": [], "eci": []}
    censored = 0
    for key, p in paper.items():
        if key not in ours or p is None:
            continue
        o = ours[key]
        if o is None:
            o, censored = horizon, censored + 1
        floor = floors[key[3]]
        logs[key[0]].append(abs(math.log10(max(o, floor) / max(p, floor))))
    every = [v for values in logs.values() for v in values]
    med = {k: (float(np.median(v)) if v else None) for k, v in logs.items()}
    families = [v for v in med.values() if v is not None]
    med["all"] = float(np.median(every)) if every else None
    return {"compared": len(every), "censored": censored, "median_log10": med,
            "worst_family": max(families) if families else None,
            "factor": None if med["all"] is None else 10 ** med["all"]}

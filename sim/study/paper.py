"""The paper's published numbers (Table 2, Appendices III-IV) and distances to them."""
from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["paper_tables", "paper_values", "reproduced_values", "distance_to_paper"]

_DATA = Path(__file__).resolve().parent / "data" / "paper_tables.json"


@lru_cache(maxsize=1)
def _load() -> str:
    return _DATA.read_text()


def paper_tables() -> dict:
    """A fresh copy of ``sim/data/paper_tables.json``."""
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


def reproduced_values(runs: list[dict], controller: str, variant: str) -> dict:
    """The same keys as :func:`paper_values`, from ``results.json`` runs."""
    step, mse, eci = {}, {}, {}
    for r in runs:
        if r["controller"] != controller or r["variant"] != variant or r.get("error"):
            continue
        mse.setdefault(r["case"], {})[controller] = r["mse"]
        eci.setdefault(r["case"], {})[controller] = r["eci"]
        for link, values in r["step"].items():
            step.setdefault(r["case"], {}).setdefault(link, {})[controller] = values
    return _flatten(step, mse, eci, controller)


def distance_to_paper(runs: list[dict], controller: str, variant: str) -> dict:
    """How far a reading is from the paper: ``|log10(ours / paper)|`` over every value
    both report and both positive (zeros in the paper cannot be compared on a log
    scale and are skipped), summarised per family and overall by the median.

    Returns ``{"compared": int, "median_log10": {family: x, "all": x}, "factor": 10**all}``;
    ``median_log10`` is None for families with nothing to compare.
    """
    paper = paper_values(controller)
    ours = reproduced_values(runs, controller, variant)
    logs: dict[str, list[float]] = {"step": [], "mse": [], "eci": []}
    for key, p in paper.items():
        o = ours.get(key)
        if o is None or p is None or not (p > 0 and o > 0):
            continue
        logs[key[0]].append(abs(math.log10(o / p)))
    every = [v for values in logs.values() for v in values]
    med = {k: (float(np.median(v)) if v else None) for k, v in logs.items()}
    med["all"] = float(np.median(every)) if every else None
    return {"compared": len(every), "median_log10": med,
            "factor": None if med["all"] is None else 10 ** med["all"]}

"""The paper's headline claims, each checked against a results file.

Every claim states its criterion; ``verdict`` is ``"reproduced"``,
``"not reproduced"`` or ``"not evaluable"`` (a run it needs is missing or
diverged). The paper's own numbers are evaluated by the same criterion, so a
claim its own tables do not support is visible as such.
"""
from __future__ import annotations

from sim.scenarios import CASE_NAMES as CASES
from sim.study.paper import paper_tables

__all__ = ["evaluate_claims"]


class _Missing(Exception):
    pass


def _index(runs: list[dict], variant: str) -> dict:
    """Runs by (case, controller); ``"links"`` holds the link names of the model."""
    out = {}
    for r in runs:
        if r["variant"] == variant:
            out[(r["case"], r["controller"])] = r
    sizes = [len(r["mse"]) for r in out.values() if r.get("mse")]
    out["links"] = tuple(f"link{i + 1}" for i in range(max(sizes, default=2)))
    return out


def _get(idx, case, ctl):
    r = idx.get((case, ctl))
    if r is None or r.get("error"):
        raise _Missing(f"{ctl} case {case} " + ("diverged" if r else "not run"))
    return r


def _paper_runs() -> list[dict]:
    """The paper's tables in the shape of results.json runs, as variant 'paper-tables'."""
    t = paper_tables()
    runs = []
    for case in CASES:
        for ctl in t["mse"][case]:
            links = t["step"].get(case, {})
            step = {link: per_ctl[ctl] for link, per_ctl in links.items()}
            runs.append({"case": case, "controller": ctl, "variant": "paper-tables",
                         "mse": t["mse"][case][ctl], "eci": t["eci"][case][ctl],
                         "eci_total": t["eci_total"][case][ctl], "step": step})
    return runs


def _pct_lower(ours: float, ref: float) -> float:
    return 100.0 * (1.0 - ours / ref)


def _mse_reduction(idx, ctl):
    values = {f"{c}/{link}": _pct_lower(_get(idx, c, ctl)["mse"][i], _get(idx, c, "lqrt")["mse"][i])
              for c in CASES for i, link in enumerate(idx["links"])}
    return min(values.values()) >= 90.0, values


def _speed(idx, ctl):
    values = {}
    for link in idx["links"]:
        mine, lqrt = _get(idx, "I", ctl)["step"][link], _get(idx, "I", "lqrt")["step"][link]
        for key in ("rise_time", "settling_time"):
            a, b = mine.get(key), lqrt.get(key)
            if a is None:
                raise _Missing(f"{ctl} {key} of {link} undefined (never reached)")
            # an LQRT that never settles is slower than any settling controller
            values[f"{link} {key}"] = 100.0 if b is None else _pct_lower(a, b)
    return min(values.values()) >= 80.0, values


def _overshoot(idx, ctl):
    values, ok = {}, True
    for link in idx["links"]:
        mine, lqrt = _get(idx, "I", ctl)["step"][link], _get(idx, "I", "lqrt")["step"][link]
        for key in ("overshoot", "undershoot"):
            values[f"{link} {key} {ctl}/lqrt"] = f"{mine[key]:.3g}/{lqrt[key]:.3g}"
            ok &= mine[key] < lqrt[key] or (mine[key] == 0 == lqrt[key])
    return ok, values


def _energy_saving(idx):
    ismc = sum(_get(idx, c, "ismc")["eci_total"] for c in CASES)
    oismc = sum(_get(idx, c, "oismc")["eci_total"] for c in CASES)
    case1 = _pct_lower(_get(idx, "I", "oismc")["eci_total"], _get(idx, "I", "ismc")["eci_total"])
    saving = _pct_lower(oismc, ismc)
    return saving > 0, {"saving over cases I-III %": saving, "saving in case I %": case1}


def _lqrt_lowest_energy(idx):
    values, ok = {}, True
    for c in CASES:
        totals = {ctl: _get(idx, c, ctl)["eci_total"] for ctl in ("ismc", "oismc", "lqrt")}
        values[c] = {k: round(v, 4) for k, v in totals.items()}
        ok &= totals["lqrt"] < min(totals["ismc"], totals["oismc"])
    return ok, values


def _lqrt_accuracy(idx):
    values, ok = {}, True
    for link in idx["links"]:
        ess = {ctl: _get(idx, "I", ctl)["step"][link]["steady_state_error"]
               for ctl in ("ismc", "oismc", "lqrt")}
        values[link] = ess
        ok &= ess["lqrt"] <= min(ess["ismc"], ess["oismc"])
    return ok, values


def _oismc_like_ismc(idx):
    values = {f"{c}/{link}": 100.0 * abs(_get(idx, c, "oismc")["mse"][i] / _get(idx, c, "ismc")["mse"][i] - 1)
              for c in CASES for i, link in enumerate(idx["links"])}
    return max(values.values()) <= 10.0, values


CLAIMS = [
    ("mse-ismc", "ISMC has >= 90 % lower MSE than LQRT in every case",
     "1 - MSE_ISMC/MSE_LQRT >= 90 % for each case and link", lambda i: _mse_reduction(i, "ismc")),
    ("mse-oismc", "OISMC has >= 90 % lower MSE than LQRT in every case",
     "1 - MSE_OISMC/MSE_LQRT >= 90 % for each case and link", lambda i: _mse_reduction(i, "oismc")),
    ("speed-ismc", "ISMC rises and settles ~90 % faster than LQRT (Case I)",
     "t_r and t_s at least 80 % shorter than LQRT's, both links (100 % where LQRT never "
     "settles within the horizon)", lambda i: _speed(i, "ismc")),
    ("speed-oismc", "OISMC rises and settles ~90 % faster than LQRT (Case I)",
     "t_r and t_s at least 80 % shorter than LQRT's, both links (100 % where LQRT never "
     "settles within the horizon)", lambda i: _speed(i, "oismc")),
    ("overshoot-ismc", "ISMC has lower overshoot and undershoot than LQRT (Case I)",
     "os and us below LQRT's (or both zero), both links", lambda i: _overshoot(i, "ismc")),
    ("overshoot-oismc", "OISMC has lower overshoot and undershoot than LQRT (Case I)",
     "os and us below LQRT's (or both zero), both links", lambda i: _overshoot(i, "oismc")),
    ("energy-oismc", "OISMC needs ~3.6 % less energy than ISMC",
     "total ECI of OISMC below ISMC's, summed over cases I-III (the paper's 3.6 % is that "
     "sum; its Case I alone gives 11.4 %)", _energy_saving),
    ("energy-lqrt", "LQRT needs the least energy", "total ECI of LQRT lowest in every case",
     _lqrt_lowest_energy),
    ("accuracy-lqrt", "LQRT has the best steady-state accuracy (Case I)",
     "e_ss of LQRT <= ISMC's and OISMC's, both links", _lqrt_accuracy),
    ("oismc-like-ismc", "OISMC tracks almost like ISMC",
     "MSE of OISMC within 10 % of ISMC's for each case and link", _oismc_like_ismc),
]


def _verdict(check, idx):
    try:
        ok, numbers = check(idx)
    except _Missing as why:
        return "not evaluable", {"missing": str(why)}
    return ("reproduced" if ok else "not reproduced"), numbers


def evaluate_claims(runs: list[dict], variant: str) -> list[dict]:
    """Each claim with its criterion, our verdict and numbers, and the paper's own."""
    ours, paper = _index(runs, variant), _index(_paper_runs(), "paper-tables")
    out = []
    for key, text, criterion, check in CLAIMS:
        verdict, numbers = _verdict(check, ours)
        paper_verdict, paper_numbers = _verdict(check, paper)
        out.append({"id": key, "variant": variant, "claim": text, "criterion": criterion,
                    "verdict": verdict, "numbers": numbers,
                    "paper_verdict": paper_verdict, "paper_numbers": paper_numbers})
    return out

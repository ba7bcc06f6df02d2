"""The paper's headline claims, second edition: scope, criterion, items and verdict.

Each claim gives its scope as the paper words it, and a criterion with the
tolerance its wording gets (:mod:`sim.studies.paper.criteria`: "approximately X" is X to
the precision it is printed with; a claim met only inside that tolerance is partly
reproduced). It is checked item by item (per case, link or
quantity) on the runs of one reading, and by the same criterion on the paper's own
tables. Quantities are compared at their resolution floors
(:func:`sim.studies.paper.published.resolution_floors`). A step time that is undefined within
the horizon is treated as later than the horizon. LQRT's steady-state error counts only
once LQRT has settled (before, it is a transient that would still fall); ISMC's and OISMC's
count as their error at the horizon, with a note where they have not settled. Energy is compared only where the controllers
track comparably. The verdict is ``reproduced``, ``partly reproduced``,
``not reproduced`` or ``not evaluable`` (with the reason).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from sim.core.scenarios import CASE_NAMES as CASES
from sim.studies.paper.criteria import (
    Figure,
    Item,
    all_of,
    at_least,
    at_most,
    energy_lower,
    tracks_no_worse,
    undetermined,
    verdict,
    within,
)
from sim.studies.paper.published import paper_tables, resolved

__all__ = ["Claim", "CLAIMS", "Evidence", "evaluate_claims", "claim_verdicts", "PAPER_DT"]

PAPER_DT = 1e-4  # s, the paper's "sampling period for all studies" of 0.1 ms
#: The paper's names of its three controllers. The claims quote the paper and are about
#: these laws alone, so they use its names, not the registry's titles (which a user may
#: change, and which a fourth controller adds to without adding claims).
_NAMES = {"ismc": "ISMC", "oismc": "OISMC", "lqrt": "LQRT"}
_TIME_WORDS = {"rise_time": "reach 90 % of the step", "settling_time": "settle"}


class _Missing(Exception):
    """A run the item needs is missing or diverged."""


@dataclass(frozen=True)
class Evidence:
    """The runs of one reading and what their numbers mean.

    Attributes
    ----------
    runs : dict
        ``results.json`` run records by ``(case, controller)``.
    links : tuple of str
        ``"link1"``, ``"link2"``, ... of the model.
    horizon : float or None
        Simulated time (s); None for the paper's tables, where every time is defined.
    dt : float
        Control step (s): the resolution floor of times.
    """

    runs: dict
    links: tuple
    horizon: float | None
    dt: float

    @classmethod
    def of(cls, runs: list[dict], reading: str, horizon: float | None, dt: float) -> "Evidence":
        chosen = {(r["case"], r["controller"]): r for r in runs if r["variant"] == reading}
        sizes = [len(r["mse"]) for r in chosen.values() if r.get("mse")]
        links = tuple(f"link{i + 1}" for i in range(max(sizes, default=2)))
        return cls(chosen, links, horizon, dt)

    def run(self, case: str, ctl: str) -> dict:
        r = self.runs.get((case, ctl))
        if r is None or r.get("error"):
            raise _Missing(f"{_NAMES.get(ctl, ctl)} case {case} " + ("diverged" if r else "not run"))
        return r

    def step(self, ctl: str, link: str) -> dict:
        """Case I step characteristics of ``link`` (None for undefined times)."""
        return self.run("I", ctl)["step"][link]

    def settled(self, ctl: str, link: str) -> bool:
        return self.step(ctl, link)["settling_time"] is not None

    def mse(self, case: str, ctl: str) -> np.ndarray:
        """Per link MSE (rad^2), raised to its resolution floor."""
        return np.array([resolved(v, "mse", self.dt) for v in self.run(case, ctl)["mse"]])

    def within(self) -> str:
        return f"within {self.horizon:g} s" if self.horizon is not None else "in the table"


def _guard(label: str, make: Callable[[], Item]) -> Item:
    try:
        return make()
    except _Missing as why:
        return undetermined(label, str(why))
    except ZeroDivisionError:  # a run that spent no energy (or had no error) to compare with
        return undetermined(label, "a ratio's reference is 0 (no energy or error to compare "
                                   "with)")


NINETY = Figure("90")


def _mse_items(ev: Evidence, ctl: str) -> list[Item]:
    def one(case, i):
        ours, lqrt = ev.mse(case, ctl)[i], ev.mse(case, "lqrt")[i]
        return at_least(f"{case}/link{i + 1}", 100.0 * (1.0 - ours / lqrt), NINETY.low,
                        nominal=NINETY.value)
    return [_guard(f"{c}/link{i + 1}", lambda c=c, i=i: one(c, i))
            for c in CASES for i in range(len(ev.links))]


def _speed_item(ev: Evidence, ctl: str, link: str, key: str) -> Item:
    label = f"{link} {key}"
    mine, lqrt = ev.step(ctl, link)[key], ev.step("lqrt", link)[key]
    words = _TIME_WORDS[key]
    if mine is None and lqrt is None:
        return undetermined(label, f"neither {_NAMES[ctl]} nor LQRT {words} {ev.within()}")
    if mine is None:
        return Item(label, None, "fails", note=f"{_NAMES[ctl]} does not {words} {ev.within()}; "
                                                 f"LQRT does, at {lqrt:.3g} s")
    if lqrt is None:
        if ev.horizon is None:
            return undetermined(label, f"LQRT's {key} is undefined")
        bound = 100.0 * (1.0 - resolved(mine, key, ev.dt) / ev.horizon)
        return at_least(label, bound, NINETY.low, lower_bound=True,
                        note=f"LQRT does not {words} {ev.within()}, so its time is longer and "
                             f"the saving at least {bound:.3g} %")
    saving = 100.0 * (1.0 - resolved(mine, key, ev.dt) / resolved(lqrt, key, ev.dt))
    return at_least(label, saving, NINETY.low, nominal=NINETY.value)


def _speed_items(ev: Evidence, ctl: str) -> list[Item]:
    return [_guard(f"{link} {key}", lambda link=link, key=key: _speed_item(ev, ctl, link, key))
            for link in ev.links for key in ("rise_time", "settling_time")]


OVERSHOOT_CUT, UNDERSHOOT_CUT = Figure("5", "pp"), Figure("31", "pp")
_SCOPE_LINK = "link1"  # the 5 % and 31 % are link 1's figures (Table 2a)


def _lower(label: str, mine: float, lqrt: float, quantity: str, dt: float) -> Item:
    """``mine`` below ``lqrt`` at the floor, or both at it (nothing to reduce)."""
    a, b = resolved(mine, quantity, dt), resolved(lqrt, quantity, dt)
    floor = resolved(0.0, quantity, dt)
    ok = a < b or a == b == floor
    return Item(label, b - a, "holds" if ok else "fails", b - a)


def _overshoot_item(ev: Evidence, ctl: str, key: str, cut: Figure | None) -> Item:
    """Link 1's ``key`` below LQRT's (``cut`` None), or LQRT's minus ours within ``cut``
    (a difference, so of the raw values: floors matter only for ratios and ties). A link
    that never reaches 90 % of the step has no overshoot: its 0 % is no reduction, and
    both overshoot items fail."""
    mine, lqrt = ev.step(ctl, _SCOPE_LINK)[key], ev.step("lqrt", _SCOPE_LINK)[key]
    if cut is None:
        item = _lower(f"{_SCOPE_LINK} {key} lower", mine, lqrt, key, ev.dt)
    else:
        item = within(f"{_SCOPE_LINK} {key} cut (pp)", lqrt - mine, cut)
    if key == "overshoot" and ev.step(ctl, _SCOPE_LINK)["rise_time"] is None:
        return dataclasses.replace(
            item, status="fails", inside_tolerance=False,
            note=f"{_NAMES[ctl]}'s {_SCOPE_LINK} does not reach 90 % of the step {ev.within()}: "
                 "a link that does not rise has no overshoot to credit")
    return item


def _overshoot_items(ev: Evidence, ctl: str) -> list[Item]:
    return [_guard(f"{_SCOPE_LINK} {key} " + ("lower" if cut is None else "cut (pp)"),
                   lambda key=key, cut=cut: _overshoot_item(ev, ctl, key, cut))
            for key, figure in (("overshoot", OVERSHOOT_CUT), ("undershoot", UNDERSHOOT_CUT))
            for cut in (None, figure)]


def _overshoot_context(ev: Evidence, ctl: str) -> dict:
    """os and us of the links outside the claim's scope, ours / LQRT's (%)."""
    out = {}
    for link in ev.links:
        if link == _SCOPE_LINK:
            continue
        try:
            mine, lqrt = ev.step(ctl, link), ev.step("lqrt", link)
        except _Missing:
            continue
        for key in ("overshoot", "undershoot"):
            out[f"{link} {key} {_NAMES[ctl]}/LQRT"] = f"{mine[key]:.3g}/{lqrt[key]:.3g}"
    return out


SAVING = Figure("3.6")


def _comparable(ev: Evidence, case: str) -> bool:
    """Tracking comparable both ways: each link's MSE within 10 % of the other's."""
    a, b = ev.mse(case, "oismc"), ev.mse(case, "ismc")
    return tracks_no_worse(a, b) and tracks_no_worse(b, a)


def _energy_oismc_items(ev: Evidence) -> list[Item]:
    def case_item(case):
        return energy_lower(f"case {case}", ev.run(case, "oismc")["eci_total"],
                            ev.run(case, "ismc")["eci_total"], ev.mse(case, "oismc"),
                            ev.mse(case, "ismc"), ("OISMC", "ISMC"))

    def summed():
        totals = {ctl: sum(ev.run(c, ctl)["eci_total"] for c in CASES) for ctl in ("oismc", "ismc")}
        saving = 100.0 * (1.0 - totals["oismc"] / totals["ismc"])
        apart = [c for c in CASES if not _comparable(ev, c)]
        if apart:
            return undetermined("I-III summed", "tracking not comparable in case(s) "
                                f"{', '.join(apart)}: the sum mixes in energy saved by not "
                                "tracking", saving)
        return within("I-III summed", saving, SAVING)

    return ([_guard(f"case {c}", lambda c=c: case_item(c)) for c in CASES]
            + [_guard("I-III summed", summed)])


def _energy_lqrt_items(ev: Evidence) -> list[Item]:
    def case_item(case):
        lqrt = ev.run(case, "lqrt")
        pairs = [energy_lower(f"vs {_NAMES[o]}", lqrt["eci_total"], ev.run(case, o)["eci_total"],
                              ev.mse(case, "lqrt"), ev.mse(case, o), ("LQRT", _NAMES[o]),
                              concedes_worse_tracking=True) for o in ("ismc", "oismc")]
        return all_of(f"case {case}", pairs, value=min(p.value for p in pairs))
    return [_guard(f"case {c}", lambda c=c: case_item(c)) for c in CASES]


EXCESS_LOW, EXCESS_HIGH = Figure("0.1", "mrad"), Figure("0.4", "mrad")


def _accuracy_items(ev: Evidence) -> list[Item]:
    items = []
    for link in ev.links:
        for other in ("ismc", "oismc"):
            label = f"{link} LQRT vs {_NAMES[other]}"
            items.append(_guard(label, lambda label=label, link=link, other=other:
                                _accuracy(ev, label, link, other, excess=False)))
            items.append(_guard(label + " excess (mrad)",
                                lambda label=label, link=link, other=other:
                                _accuracy(ev, label + " excess (mrad)", link, other, excess=True)))
    return items


def _accuracy(ev: Evidence, label: str, link: str, other: str, *, excess: bool) -> Item:
    e_lqrt = ev.step("lqrt", link)["steady_state_error"]
    e_other = ev.step(other, link)["steady_state_error"]
    if not ev.settled("lqrt", link):
        return undetermined(label, f"LQRT has not settled {ev.within()}: its e_ss "
                                   f"({e_lqrt:.3g} rad) is a transient value, not a steady state")
    note = "" if ev.settled(other, link) else \
        f"{_NAMES[other]} has not settled {ev.within()} (e_ss {e_other:.3g} rad at the end)"
    if excess:  # a difference, so raw values: floors matter only for ratios and ties
        return within(label, 1e3 * (e_other - e_lqrt), EXCESS_LOW, EXCESS_HIGH, note=note)
    a, b = resolved(e_lqrt, "steady_state_error", ev.dt), resolved(e_other, "steady_state_error", ev.dt)
    return Item(label, e_lqrt, "holds" if a <= b else "fails", b - a, note=note)


def _oismc_like_items(ev: Evidence) -> list[Item]:
    def one(case, i):
        ratio = ev.mse(case, "oismc")[i] / ev.mse(case, "ismc")[i]
        return at_most(f"{case}/link{i + 1}", 100.0 * abs(ratio - 1.0), 10.0)
    return [_guard(f"{c}/link{i + 1}", lambda c=c, i=i: one(c, i))
            for c in CASES for i in range(len(ev.links))]


@dataclass(frozen=True)
class Claim:
    """One headline claim of the paper and how it is checked.

    ``check(evidence)`` gives the items; ``context(evidence)``, if set, numbers the claim
    does not speak about but a reader will want beside it.
    """

    id: str
    claim: str
    scope: str
    criterion: str
    check: Callable[[Evidence], list[Item]]
    context: Callable[[Evidence], dict] | None = None


def _mse_claim(ctl: str) -> Claim:
    name = _NAMES[ctl]
    return Claim(
        f"mse-{ctl}",
        f"{name} reduces the MSE against LQRT \"by approximately more than 90 % ... for all "
        "studies\" (Sec. 4.2; Fig. 7, Appendix III)",
        "Cases I-III, every link (Appendix III)",
        f"1 - MSE_{name} / MSE_LQRT >= {NINETY.low:g} % for each case and link "
        f"(\"approximately more than 90 %\": {NINETY}); met only inside that tolerance "
        "(below 90 %) on some item, the claim is partly reproduced: the tolerance decides it",
        lambda ev: _mse_items(ev, ctl))


def _speed_claim(ctl: str) -> Claim:
    name = _NAMES[ctl]
    return Claim(
        f"speed-{ctl}",
        f"{name}'s rise and settling times are \"very fast, i.e. almost 90 % faster than the "
        "LQRT\" (Sec. 4.1, Table 2)",
        "Case I, t_r and t_s of every link (Table 2)",
        f"1 - t_{name} / t_LQRT >= {NINETY.low:g} % for each (\"almost 90 %\": {NINETY}). "
        "Not reaching a time within the horizon when LQRT does fails; LQRT not reaching it "
        "means t_LQRT > horizon, which bounds the saving from below",
        lambda ev: _speed_items(ev, ctl))


def _overshoot_claim(ctl: str) -> Claim:
    name = _NAMES[ctl]
    return Claim(
        f"overshoot-{ctl}",
        f"{name} reduces the overshoot and undershoot against LQRT \"approximately by 5% and "
        "31%\" (Sec. 4.1)",
        "Case I, link 1: the figures are link 1's (Table 2a: 10.06 - 5.25 = 4.81 and "
        "31.22 - 0 = 31.22 percentage points); other links are shown, not judged",
        f"os and us below LQRT's (or both at the {resolved(0.0, 'overshoot', 1.0):g} % floor), and "
        f"the cuts os_LQRT - os_{name} within {OVERSHOOT_CUT} and us_LQRT - us_{name} within "
        f"{UNDERSHOOT_CUT}. A link 1 that does not reach 90 % of the step has no overshoot to "
        "credit: its overshoot items fail",
        lambda ev: _overshoot_items(ev, ctl), lambda ev: _overshoot_context(ev, ctl))


CLAIMS: list[Claim] = [
    _mse_claim("ismc"), _mse_claim("oismc"), _speed_claim("ismc"), _speed_claim("oismc"),
    _overshoot_claim("ismc"), _overshoot_claim("oismc"),
    Claim("energy-oismc",
          "\"OISM successfully reduces energy consumption by 3.6 %, while it offers almost "
          "similar performance compared to ISMC\" (Sec. 4.3, abstract)",
          "total ECI (Appendix IV); the 3.6 % is the saving summed over Cases I-III",
          "per case, OISMC's total ECI below ISMC's where OISMC tracks no worse (each link's "
          "MSE at most 10 % above ISMC's); more energy where ISMC tracks no worse fails; a "
          "saving made while tracking worse is not comparable (energy saved by not tracking). "
          f"Summed over I-III: a saving within {SAVING}, judged only where tracking is "
          "comparable (MSE within 10 % both ways) in every case",
          _energy_oismc_items),
    Claim("energy-lqrt",
          "\"the LQRT offers low energy consumption compared to the ISMC and OISM schemes, but "
          "it penalises position tracking performances\" (Sec. 4.3)",
          "total ECI in every case, against ISMC and OISMC",
          "per case, LQRT's total ECI below both others'. The claim concedes LQRT's worse "
          "tracking, so a lower LQRT energy holds however LQRT tracks; a higher one fails where "
          "the other controller tracks no worse (MSE at most 10 % above LQRT's), and is not "
          "comparable where the other saves energy by tracking worse",
          _energy_lqrt_items),
    Claim("accuracy-lqrt",
          "LQRT has the better steady-state accuracy; ISMC's and OISMC's e_ss exceed it by "
          "\"approximately 0.1 to 0.4 milliradian\" (Sec. 4.1; Sec. 5)",
          "Case I, e_ss of every link (Table 2)",
          f"e_ss of LQRT <= ISMC's and OISMC's at the {resolved(0.0, 'steady_state_error', 1.0):g}"
          f" rad floor, and the excess e_ss - e_ss,LQRT within {EXCESS_LOW} to {EXCESS_HIGH}. "
          "A steady-state error needs a settled run: while LQRT has not settled (no settling "
          "time within the horizon) its e_ss is a transient value and the item is undetermined",
          _accuracy_items),
    Claim("oismc-like-ismc",
          "\"OISMC offers performances almost similar to ISMC\" (abstract; Sec. 5: \"almost "
          "similar ... tracking performance under various cases\")",
          "MSE of every case and link (Appendix III)",
          "|MSE_OISMC / MSE_ISMC - 1| <= 10 % for each case and link (the tolerance we give "
          "\"almost similar\"; the paper's own largest is 4.6 %)",
          _oismc_like_items),
]


def _judge(ev: Evidence) -> list[tuple[Claim, str, str, list[Item]]]:
    out = []
    for claim in CLAIMS:
        items = claim.check(ev)
        v, reason = verdict(items)
        out.append((claim, v, reason, items))
    return out


def _paper_runs() -> list[dict]:
    """The paper's tables in the shape of results.json runs, as reading 'paper-tables'."""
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


@lru_cache(maxsize=1)
def _paper_judgement():
    ev = Evidence.of(_paper_runs(), "paper-tables", None, PAPER_DT)
    return ev, _judge(ev)


def claim_verdicts(runs: list[dict], reading: str, *, horizon: float, dt: float) -> dict[str, str]:
    """``{claim id: verdict}`` on the runs of ``reading`` (no paper, no items: for sweeps)."""
    return {c.id: v for c, v, _, _ in _judge(Evidence.of(runs, reading, horizon, dt))}


def evaluate_claims(runs: list[dict], reading: str, *, horizon: float, dt: float) -> list[dict]:
    """Each claim with scope, criterion, our verdict, reason and items, and the same for the
    paper's own tables. ``horizon`` and ``dt`` (s) are those of the runs."""
    ev = Evidence.of(runs, reading, horizon, dt)
    paper_ev, paper = _paper_judgement()
    out = []
    for (claim, v, reason, items), (_, pv, preason, pitems) in zip(_judge(ev), paper):
        out.append({
            "id": claim.id, "variant": reading, "claim": claim.claim, "scope": claim.scope,
            "criterion": claim.criterion, "horizon": horizon,
            "verdict": v, "reason": reason, "numbers": {i.label: i.value for i in items},
            "items": [i.as_dict() for i in items],
            "context": claim.context(ev) if claim.context else {},
            "paper_verdict": pv, "paper_reason": preason,
            "paper_numbers": {i.label: i.value for i in pitems},
            "paper_items": [i.as_dict() for i in pitems],
            "paper_context": claim.context(paper_ev) if claim.context else {}})
    return out

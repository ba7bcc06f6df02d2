"""Claims, second edition: each criterion on small synthetic runs (holds, fails, boundary).

The runs start from the paper's own tables (whose verdicts are pinned below) and change
one number at a time, so each test moves one item across its threshold.
"""
import copy

import pytest

from sim.studies.paper.claims import evaluate_claims
from sim.studies.paper.criteria import (
    Figure,
    Item,
    at_least,
    energy_lower,
    printed_tolerance,
    tracks_no_worse,
    verdict,
    within,
)
from sim.studies.paper.published import paper_tables

DT, T = 1e-4, 10.0


def paper_like_runs() -> list[dict]:
    """results.json-shaped runs holding the paper's numbers, as variant "x"."""
    t = paper_tables()
    runs = []
    for case, per_ctl in t["mse"].items():
        for ctl, mse in per_ctl.items():
            step = {link: copy.deepcopy(v[ctl]) for link, v in t["step"].get(case, {}).items()}
            runs.append({"case": case, "controller": ctl, "variant": "x", "mse": list(mse),
                         "eci": list(t["eci"][case][ctl]), "eci_total": t["eci_total"][case][ctl],
                         "step": step, "error": None})
    return runs


def run_of(runs, case, ctl):
    return next(r for r in runs if r["case"] == case and r["controller"] == ctl)


def judge(runs, claim_id, horizon=T):
    return next(c for c in evaluate_claims(runs, "x", horizon=horizon, dt=DT) if c["id"] == claim_id)


def item(claim, label):
    return next(i for i in claim["items"] if i["label"] == label)


# --- the generic rules ----------------------------------------------------------------------

@pytest.mark.parametrize("text, tol", [("90", 5.0), ("31", 0.5), ("5", 0.5), ("3.6", 0.05),
                                       ("0.4", 0.05), ("100", 50.0), ("0.25", 0.005)])
def test_printed_tolerance_is_half_the_last_significant_digit(text, tol):
    assert printed_tolerance(text) == pytest.approx(tol)
    assert Figure(text).low == pytest.approx(float(text) - tol)


def test_at_least_boundary_and_tolerance_note():
    ninety = Figure("90")
    assert at_least("a", 85.0, ninety.low, nominal=90).status == "holds"  # on the boundary
    assert at_least("a", 85.0, ninety.low, nominal=90).margin == 0
    assert "within the tolerance" in at_least("a", 86.0, ninety.low, nominal=90).note
    assert at_least("a", 91.0, ninety.low, nominal=90).note == ""
    assert at_least("a", 84.99, ninety.low, nominal=90).status == "fails"
    # a lower bound that misses the threshold decides nothing
    assert at_least("a", 40.0, ninety.low, lower_bound=True).status == "undetermined"
    assert at_least("a", 88.0, ninety.low, lower_bound=True).status == "holds"


def test_within_a_printed_figure_and_range():
    assert within("a", 4.5, Figure("5")).status == "holds"
    assert within("a", 4.49, Figure("5")).status == "fails"
    rng = (Figure("0.1"), Figure("0.4"))
    assert within("a", 0.45, *rng).status == "holds" and "tolerance" in within("a", 0.45, *rng).note
    assert within("a", 0.46, *rng).status == "fails"


@pytest.mark.parametrize("statuses, expected", [
    (["holds", "holds"], "reproduced"),
    (["holds", "fails"], "partly reproduced"),
    (["holds", "fails", "undetermined"], "partly reproduced"),
    (["fails", "fails"], "not reproduced"),
    (["fails", "undetermined"], "not reproduced"),
    (["holds", "undetermined"], "not evaluable"),
    (["undetermined"], "not evaluable"),
])
def test_verdict_from_items(statuses, expected):
    items = [Item(f"i{k}", 1.0, s, note="why" if s == "undetermined" else "") for k, s in enumerate(statuses)]
    v, reason = verdict(items)
    assert v == expected
    assert (reason != "") == (expected == "not evaluable")
    inside = [Item("a", 86.0, "holds", inside_tolerance=True), Item("b", 95.0, "holds")]
    assert verdict(inside)[0] == "partly reproduced" and "tolerance decides" in verdict(inside)[1]


def test_tracking_comparable_boundary_is_ten_percent():
    assert tracks_no_worse([1.10, 1.0], [1.0, 1.0])
    assert not tracks_no_worse([1.1001, 1.0], [1.0, 1.0])


def test_energy_is_compared_only_where_tracking_is_comparable():
    names = ("A", "B")
    same, worse = [1.0, 1.0], [3.0, 1.0]
    assert energy_lower("c", 90, 100, same, same, names).status == "holds"
    assert energy_lower("c", 110, 100, same, same, names).status == "fails"
    saved_by_not_tracking = energy_lower("c", 90, 100, worse, same, names)
    assert saved_by_not_tracking.status == "undetermined" and "not tracking" in saved_by_not_tracking.note
    assert energy_lower("c", 110, 100, same, worse, names).status == "undetermined"  # B saves by not tracking
    assert energy_lower("c", 110, 100, worse, same, names).status == "fails"  # worse on both counts
    assert energy_lower("c", 90, 100, worse, same, names, concedes_worse_tracking=True).status == "holds"
    # no energy at all (g = 0, arm at rest): no saving, not a division by zero
    assert energy_lower("c", 0.0, 0.0, same, same, names).status == "fails"
    assert energy_lower("c", 5.0, 0.0, same, same, names).value == -float("inf")


# --- the paper's own tables under the same criteria ------------------------------------------

PAPER_VERDICTS = {"mse-ismc": "reproduced", "mse-oismc": "reproduced",
                  "speed-ismc": "partly reproduced", "speed-oismc": "partly reproduced",
                  "overshoot-ismc": "reproduced", "overshoot-oismc": "reproduced",
                  "energy-oismc": "partly reproduced", "energy-lqrt": "reproduced",
                  "accuracy-lqrt": "partly reproduced", "oismc-like-ismc": "reproduced"}


def test_paper_tables_verdicts():
    claims = evaluate_claims(paper_like_runs(), "x", horizon=T, dt=DT)
    assert {c["id"]: c["paper_verdict"] for c in claims} == PAPER_VERDICTS
    # the same numbers as "ours" give the same verdicts
    assert {c["id"]: c["verdict"] for c in claims} == PAPER_VERDICTS
    energy = next(c for c in claims if c["id"] == "energy-oismc")
    assert energy["paper_numbers"]["I-III summed"] == pytest.approx(3.614, abs=1e-3)
    assert energy["paper_numbers"]["case III"] < 0  # the paper's Case III: OISMC uses more


# --- each claim: holds, fails, boundary ------------------------------------------------------

def set_mse_reduction(runs, ctl, case, link, percent):
    lqrt = run_of(runs, case, "lqrt")["mse"][link]
    run_of(runs, case, ctl)["mse"][link] = lqrt * (1 - percent / 100)


@pytest.mark.parametrize("percent, expected", [(95.0, "reproduced"), (90.0, "reproduced"),
                                               (89.9, "partly reproduced"),
                                               (85.0, "partly reproduced"),
                                               (84.9, "partly reproduced")])
def test_mse_reduction(percent, expected):
    runs = paper_like_runs()
    set_mse_reduction(runs, "ismc", "II", 0, percent)
    claim = judge(runs, "mse-ismc")
    assert claim["verdict"] == expected
    if percent == 85.0:
        assert item(claim, "II/link1")["margin"] == pytest.approx(0, abs=1e-9)
        assert "tolerance" in item(claim, "II/link1")["note"]


def test_a_claim_met_only_inside_the_printed_tolerance_is_partly_reproduced():
    """Issue 24: mse-ismc was "reproduced" at 85.9 % and 86.0 % against "approximately 90 %"
    only because 90 is printed to the nearest 10; every item holding, some only inside the
    tolerance, is now partly reproduced, and the reason says the tolerance decides it."""
    runs = paper_like_runs()
    set_mse_reduction(runs, "ismc", "I", 0, 85.9)
    set_mse_reduction(runs, "ismc", "III", 0, 86.0)
    claim = judge(runs, "mse-ismc")
    assert claim["verdict"] == "partly reproduced"
    assert all(i["status"] == "holds" for i in claim["items"])
    assert claim["reason"].startswith("the printed tolerance decides it: I/link1, III/link1 hold")
    inside = [i["label"] for i in claim["items"] if i.get("inside_tolerance")]
    assert inside == ["I/link1", "III/link1"]
    assert all("inside_tolerance" not in i for i in claim["paper_items"])  # only where set
    assert claim["paper_verdict"] == "reproduced" and claim["paper_reason"] == ""


def test_a_link_that_does_not_rise_has_no_overshoot_to_credit():
    """Issue 24: overshoot-oismc was partly reproduced on the strength of a 0 % overshoot of
    a link 1 that never rises (and undershoots 116 %)."""
    runs = paper_like_runs()
    step = run_of(runs, "I", "oismc")["step"]["link1"]
    step.update(rise_time=None, settling_time=None, overshoot=0.0, undershoot=116.3)
    claim = judge(runs, "overshoot-oismc")
    assert claim["verdict"] == "not reproduced"
    for label in ("link1 overshoot lower", "link1 overshoot cut (pp)"):
        assert item(claim, label)["status"] == "fails"
        assert "does not rise has no overshoot" in item(claim, label)["note"]
    step.update(undershoot=0.0)  # the undershoot alone holds: partly
    assert judge(runs, "overshoot-oismc")["verdict"] == "partly reproduced"


def set_times(runs, ctl, link, rise, settle):
    step = run_of(runs, "I", ctl)["step"][link]
    step["rise_time"], step["settling_time"] = rise, settle


@pytest.mark.parametrize("ismc, lqrt, expected", [
    ((0.1, 0.5), (2.0, 10.0), "reproduced"),           # 95 % both
    ((0.3, 1.5), (2.0, 10.0), "partly reproduced"),    # 85 % both: the tolerance decides
    ((0.31, 1.5), (2.0, 10.0), "partly reproduced"),   # t_r 84.5 %
    ((1.0, 5.0), (2.0, 10.0), "not reproduced"),
    ((0.1, 1.0), (2.0, None), "reproduced"),           # LQRT unsettled in 10 s: >= 90 %
    ((0.1, 2.0), (2.0, None), "not evaluable"),        # >= 80 % only: undecided
    ((None, None), (2.0, None), "not reproduced"),     # never rises while LQRT does
])
def test_speed(ismc, lqrt, expected):
    runs = paper_like_runs()
    for link in ("link1", "link2"):
        set_times(runs, "ismc", link, *ismc)
        set_times(runs, "lqrt", link, *lqrt)
    assert judge(runs, "speed-ismc")["verdict"] == expected


@pytest.mark.parametrize("ismc_os, expected", [(5.56, "reproduced"), (5.57, "partly reproduced"),
                                               (20.0, "not reproduced")])
def test_overshoot_link_one_is_the_scope(ismc_os, expected):
    runs = paper_like_runs()  # LQRT link 1: os 10.06, us 31.22
    run_of(runs, "I", "ismc")["step"]["link1"]["overshoot"] = ismc_os  # cut 4.5 (boundary), 4.49, < 0
    if ismc_os == 20.0:
        run_of(runs, "I", "ismc")["step"]["link1"]["undershoot"] = 40.0
    run_of(runs, "I", "ismc")["step"]["link2"]["overshoot"] = 50.0  # outside the scope: ignored
    claim = judge(runs, "overshoot-ismc")
    assert claim["verdict"] == expected
    assert all(not i["label"].startswith("link2") for i in claim["items"])
    assert "link2 overshoot ISMC/LQRT" in claim["context"]


def test_overshoot_zeros_at_the_floor_tie():
    runs = paper_like_runs()
    run_of(runs, "I", "lqrt")["step"]["link1"]["undershoot"] = 0.0
    run_of(runs, "I", "ismc")["step"]["link1"]["undershoot"] = 0.0014  # below the 0.1 % floor
    assert item(judge(runs, "overshoot-ismc"), "link1 undershoot lower")["status"] == "holds"


def set_energy(runs, case, ctl, total):
    run_of(runs, case, ctl)["eci_total"] = total


def test_energy_oismc_holds_only_with_comparable_tracking():
    runs = paper_like_runs()
    for case in ("I", "II", "III"):  # a 3.6 % saving in every case, tracking as in the paper
        set_energy(runs, case, "oismc", 0.964 * run_of(runs, case, "ismc")["eci_total"])
    assert judge(runs, "energy-oismc")["verdict"] == "reproduced"
    set_energy(runs, "I", "oismc", 0.9 * run_of(runs, "I", "ismc")["eci_total"])
    assert judge(runs, "energy-oismc")["verdict"] == "partly reproduced"  # the sum is off 3.6
    # the same energies, but OISMC lets link 1 sag in case III: not comparable, not a saving
    run_of(runs, "III", "oismc")["mse"][0] *= 50
    claim = judge(runs, "energy-oismc")
    assert item(claim, "case III")["status"] == "undetermined"
    assert item(claim, "I-III summed")["status"] == "undetermined"
    assert claim["verdict"] == "not evaluable" and "not tracking" in claim["reason"]


def test_energy_oismc_more_energy_at_worse_tracking_fails():
    runs = paper_like_runs()
    set_energy(runs, "I", "oismc", 1.5 * run_of(runs, "I", "ismc")["eci_total"])
    run_of(runs, "I", "oismc")["mse"][0] *= 50
    assert item(judge(runs, "energy-oismc"), "case I")["status"] == "fails"


@pytest.mark.parametrize("ratio, status", [(1.10, "holds"), (1.11, "undetermined")])
def test_energy_oismc_tracking_boundary(ratio, status):
    runs = paper_like_runs()
    ismc = run_of(runs, "II", "ismc")["mse"]
    run_of(runs, "II", "oismc")["mse"] = [ismc[0] * ratio, ismc[1]]
    assert item(judge(runs, "energy-oismc"), "case II")["status"] == status


def test_energy_lqrt_concedes_worse_tracking_but_not_more_energy():
    runs = paper_like_runs()
    assert judge(runs, "energy-lqrt")["verdict"] == "reproduced"
    set_energy(runs, "II", "lqrt", 9000.0)  # above ISMC's 8875, which tracks better
    assert judge(runs, "energy-lqrt")["verdict"] == "partly reproduced"


def set_ess(runs, ctl, link, value, settled=True):
    step = run_of(runs, "I", ctl)["step"][link]
    step["steady_state_error"] = value
    step["settling_time"] = 5.0 if settled else None


@pytest.mark.parametrize("excess_mrad, expected", [(0.3, "reproduced"),
                                                   (0.45, "partly reproduced"),  # tolerance only
                                                   (0.46, "partly reproduced")])
def test_accuracy_excess(excess_mrad, expected):
    runs = paper_like_runs()
    for link in ("link1", "link2"):
        set_ess(runs, "lqrt", link, 0.0)
        for ctl in ("ismc", "oismc"):
            set_ess(runs, ctl, link, 2e-4)
    set_ess(runs, "oismc", "link2", excess_mrad * 1e-3)
    assert judge(runs, "accuracy-lqrt")["verdict"] == expected


def test_accuracy_of_an_unsettled_lqrt_is_not_a_steady_state():
    runs = paper_like_runs()
    for link in ("link1", "link2"):
        set_ess(runs, "lqrt", link, 0.2345, settled=False)
    claim = judge(runs, "accuracy-lqrt")
    assert claim["verdict"] == "not evaluable"
    assert "has not settled within 10 s" in claim["reason"] and "transient" in claim["reason"]
    for link in ("link1", "link2"):
        set_ess(runs, "lqrt", link, 6e-4)  # settled at a longer horizon, above every other
    assert judge(runs, "accuracy-lqrt", horizon=80.0)["verdict"] == "not reproduced"


@pytest.mark.parametrize("ratio, expected", [(1.05, "reproduced"), (1.10, "reproduced"),
                                             (1.1001, "partly reproduced")])
def test_oismc_like_ismc(ratio, expected):
    runs = paper_like_runs()
    for case in ("I", "II", "III"):
        run_of(runs, case, "oismc")["mse"] = list(run_of(runs, case, "ismc")["mse"])
    run_of(runs, "II", "oismc")["mse"][1] *= ratio
    assert judge(runs, "oismc-like-ismc")["verdict"] == expected


def test_a_diverged_run_leaves_its_items_undetermined():
    runs = paper_like_runs()
    run_of(runs, "I", "oismc")["error"] = "oismc diverged in case I at t = 0.0439 s (...)"
    claim = judge(runs, "oismc-like-ismc")
    assert item(claim, "I/link1")["status"] == "undetermined"
    assert "OISMC case I diverged" in item(claim, "I/link1")["note"]

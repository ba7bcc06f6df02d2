"""The robust distance to the paper: resolution floors, censored times, what is compared."""
import math

import numpy as np
import pytest

from sim.studies.paper.published import (
    RESOLUTION,
    distance_to_paper,
    paper_tables,
    resolution_floors,
    resolved,
)

DT, T = 1e-4, 10.0


def paper_as_runs(controller: str) -> list[dict]:
    """The paper's own numbers for one controller, as results.json runs of variant "x"."""
    t = paper_tables()
    return [{"case": case, "controller": controller, "variant": "x",
             "mse": list(t["mse"][case][controller]), "eci": list(t["eci"][case][controller]),
             "step": {link: dict(v[controller]) for link, v in t["step"].get(case, {}).items()},
             "error": None} for case in t["mse"]]


def distance(runs, ctl="oismc"):
    return distance_to_paper(runs, ctl, "x", dt=DT, horizon=T)


def test_floors_are_documented_values():
    floors = resolution_floors(DT)
    assert floors == {"rise_time": DT, "settling_time": DT, "overshoot": 0.1, "undershoot": 0.1,
                      "steady_state_error": 1e-4, "mse": 1e-8, "eci": 1e-2}
    assert set(RESOLUTION) | {"rise_time", "settling_time"} == set(floors)
    assert resolved(3e-9, "steady_state_error", DT) == 1e-4
    assert resolved(0.25, "overshoot", DT) == 0.25


def test_the_paper_is_at_distance_zero_from_itself():
    d = distance(paper_as_runs("lqrt"), "lqrt")
    assert d["median_log10"]["all"] == 0 and d["factor"] == 1
    # the paper's zeros (LQRT's e_ss, ISMC's undershoot) are compared at their floor
    assert d["compared"] == 22 and d["censored"] == 0


def test_unresolved_values_count_as_the_paper_s_printed_zero():
    runs = paper_as_runs("lqrt")
    step = runs[0]["step"]["link1"]
    step["steady_state_error"] = 3e-9      # paper: 0
    d_ess = distance(runs, "lqrt")
    assert d_ess["median_log10"]["step"] == 0
    runs = paper_as_runs("ismc")
    runs[0]["step"]["link2"]["undershoot"] = 0.0014   # paper: 0 %
    assert distance(runs, "ismc")["median_log10"]["step"] == 0


def test_tiny_values_against_printed_ones_are_bounded_by_the_floor():
    """An overshoot of 0.0014 % against the paper's 6.18 % counts as log10(6.18 / 0.1), not
    log10(6.18 / 0.0014); an e_ss of 3e-9 rad against 5e-4 as log10(5)."""
    runs = paper_as_runs("oismc")
    tiny = {"rise_time": 1e-6, "settling_time": 1e-6, "overshoot": 0.0014, "undershoot": 0.0014,
            "steady_state_error": 3e-9}
    floors = resolution_floors(DT)
    expected = []
    for link, paper in paper_tables()["step"]["I"].items():
        runs[0]["step"][link] = dict(tiny)
        expected += [abs(math.log10(max(v, floors[k]) / max(paper["oismc"][k], floors[k])))
                     for k, v in tiny.items()]
    assert distance(runs)["median_log10"]["step"] == pytest.approx(float(np.median(expected)))
    assert sorted(expected)[:2] == [0.0, 0.0]  # both undershoots: 0.0014 and the paper's 0
    assert max(expected) < math.log10(2.6 / 1e-4) + 1e-12


def test_undefined_times_are_scored_as_the_horizon():
    runs = paper_as_runs("oismc")
    runs[0]["step"]["link1"]["rise_time"] = None      # paper 0.12 s
    runs[0]["step"]["link1"]["settling_time"] = None  # paper 2.59 s
    d = distance(runs)
    assert d["compared"] == 22 and d["censored"] == 2
    longer = distance_to_paper(runs, "oismc", "x", dt=DT, horizon=80.0)
    assert longer["compared"] == 22


def test_diverged_runs_are_left_out():
    runs = paper_as_runs("oismc")
    runs[1]["error"] = "oismc diverged in case II at t = 0.1 s (...)"
    assert distance(runs)["compared"] == 22 - 4   # case II: MSE and ECI of two links

"""The reading search: prefixes measured as runs, the variants that matter, the search's
bookkeeping on a small grid (CasADi VM, 1 ms steps), and ``python -m sim.readings``."""
import json
import math

import numpy as np
import pytest

from sim.core.metrics import measure, measure_horizons
from sim.core.model import load_model
from sim.core.scenarios import paper_cases
from sim.core.trajectory import Trajectory, run_status
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.readings import main
from sim.studies.common.gravity_floor import (
    gravity_reference_eci,
    gravity_reference_eci_at,
)
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller
from sim.studies.paper.published import distance_to_paper
from sim.studies.paper.result import run_record
from sim.studies.paper.run import run_study
from sim.studies.readings.run import load_convention, relevant_readings, search_readings
from sim.studies.readings.spec import GRAVITY, SearchSettings

DT = 1e-3


def prefix(traj: Trajectory, horizon: float, bound: float) -> Trajectory:
    k = int(round(horizon / traj.dt))
    return Trajectory(t=traj.t[: k + 1], x=traj.x[: k + 1], u=traj.u[:k], xi=traj.xi[: k + 1],
                      dt=traj.dt, status=run_status(traj.t[: k + 1], traj.x[: k + 1], bound))


@pytest.mark.parametrize("controller, reading, horizons", [
    ("lqrt", "paper", (0.5, 1.0, 2.0)),
    ("ismc", "paper", (0.25, 2.0)),
    ("oismc", "oismc-eq9-sign", (0.02, 0.05, 0.1)),   # diverges at 0.0439 s (1 ms steps: later)
])
def test_measure_horizons_equals_measure_of_each_prefix(arm2, controller, reading, horizons):
    settings = SimulationSettings(dt=DT, duration=2.0)
    sim = Simulator(arm2, design_controller(controller, arm2, resolve_reading(reading)), settings,
                    mode="vm")
    case = paper_cases()["I"]
    traj = sim.simulate(case.x0, reference_input(case))
    for horizon, got in zip(horizons, measure_horizons(traj, case, horizons)):
        want = measure(prefix(traj, horizon, settings.divergence_bound), case)
        assert got.status == want.status, horizon
        if want.completed:
            np.testing.assert_array_equal(got.mse, want.mse)
            np.testing.assert_array_equal(got.eci, want.eci)
            assert {k: v.as_dict() for k, v in got.step.items()} == \
                {k: v.as_dict() for k, v in want.step.items()}
    if controller == "oismc":
        statuses = [m.completed for m in measure_horizons(traj, case, horizons)]
        assert statuses[0] and not statuses[-1]


def test_measure_horizons_refuses_a_horizon_off_the_grid(arm2):
    sim = Simulator(arm2, design_controller("lqrt", arm2, resolve_reading("paper")),
                    SimulationSettings(dt=DT, duration=1.0), mode="vm")
    case = paper_cases()["I"]
    traj = sim.simulate(case.x0, reference_input(case))
    for bad in (0.0005, 2.0, 0.0):
        with pytest.raises(ValueError, match="whole multiple"):
            measure_horizons(traj, case, [bad])


def test_gravity_floor_prefixes_and_grid(arm2):
    case = paper_cases()["II"]
    five, ten = gravity_reference_eci_at(arm2, case, 1e-4, [5.0, 10.0])
    assert ten == gravity_reference_eci(arm2, case, SimulationSettings(dt=1e-4, duration=10.0))
    assert five == gravity_reference_eci(arm2, case, SimulationSettings(dt=1e-4, duration=5.0))
    (coarse,) = gravity_reference_eci_at(arm2, case, 1e-3, [10.0])
    np.testing.assert_allclose(coarse, ten, rtol=1e-4)  # the search's 1 ms grid


def test_conventions_load_their_models():
    assert load_convention("arm2", GRAVITY["hanging"]).name == "arm2_hanging"
    assert load_convention("arm2", GRAVITY["upright"]).name == "arm2_upright"
    free = load_convention("arm2", GRAVITY["no-gravity"])
    assert free.name == "arm2" and free.p[free.parameter_names.index("g")] == 0.0
    np.testing.assert_array_equal(free.G([0.3, 0.4]), [0.0, 0.0])
    # the nominal terms of a law designed on it have no gravity either
    ismc = design_controller("ismc", free, resolve_reading("paper"))
    assert ismc._nominal.p[free.parameter_names.index("g")] == 0.0


def test_relevant_variants(arm2):
    readings = ("ismc-inertia", "ismc-zero-start", "sine-start-zero", "oismc-compensated", "appendix-ii")
    assert relevant_readings("ismc", arm2, readings) == ("ismc-inertia", "ismc-zero-start", "sine-start-zero")
    assert relevant_readings("oismc", arm2, readings) == ("sine-start-zero", "oismc-compensated", "appendix-ii")
    assert relevant_readings("lqrt", arm2, readings) == ("sine-start-zero", "appendix-ii")
    with pytest.warns(UserWarning, match="appendix-ii skipped"):
        assert relevant_readings("lqrt", load_model("arm3"), readings) == ("sine-start-zero",)


@pytest.mark.parametrize("kwargs, needle", [
    ({"horizons": (0.5, 0.0005)}, "not a whole multiple of dt"),
    ({"horizons": ()}, "must not be empty"),
    ({"gravity": ("sideways",)}, "choose from"),
    ({"readings": ("paper",)}, "choose from"),
    ({"top": 0}, "top"),
])
def test_search_settings_are_validated(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        SearchSettings(**{"dt": DT, **kwargs})


SMALL = SearchSettings(horizons=(0.5, 1.0), dt=DT, controllers=("ismc", "lqrt"),
                       readings=("ismc-inertia", "sine-start-zero", "appendix-ii"), top=3)


@pytest.fixture(scope="module")
def small_search():
    ticks = []

    def progress(total):
        ticks.append(total)
        return lambda k: ticks.append(k)
    data = search_readings("arm2", SMALL, mode="vm", progress=progress)
    return data, ticks


def test_search_runs_each_distinct_run_once(small_search):
    data, ticks = small_search
    # per law: case I once, cases II and III from pi/2 and from 0; ISMC 2 laws, LQRT 2 laws,
    # on each of the four conventions
    assert data["config"]["runs_simulated"] == 5 * (2 + 2) * 4
    assert ticks[0] == data["config"]["runs_simulated"] and len(ticks) == 1 + ticks[0]
    assert data["config"]["relevant_variants"]["hanging/lqrt"] == ["sine-start-zero", "appendix-ii"]
    pairs = {(r["controller"], r["gravity"], r["variant"], r["horizon"]) for r in data["readings"]}
    assert len(pairs) == len(data["readings"]) == 2 * 4 * 4 * 2


def test_search_closest_are_the_smallest_distances(small_search):
    data, _ = small_search
    for ctl, top in data["closest"].items():
        assert len(top) == 3
        everything = sorted(r["distance"]["median_log10"]["all"] for r in data["readings"]
                            if r["controller"] == ctl)
        assert [r["distance"]["median_log10"]["all"] for r in top] == everything[:3]


def test_search_as_printed_matches_the_study(small_search, arm2):
    """The search's (as printed, paper, 1 s) reading is the study's run at 1 s."""
    data, _ = small_search
    settings = SimulationSettings(dt=DT, duration=1.0)
    for ctl in ("ismc", "lqrt"):
        records = [run_record(r, None) for r in run_study(arm2, ["I", "II", "III"], [ctl],
                                                          resolve_reading("paper"), settings, mode="vm")]
        want = distance_to_paper(records, ctl, "paper", dt=DT, horizon=1.0)
        got = next(r["distance"] for r in data["readings"] if r["controller"] == ctl and
                   r["gravity"] == "as-printed" and r["variant"] == "paper" and r["horizon"] == 1.0)
        assert got["compared"] == want["compared"] and got["censored"] == want["censored"]
        for family, value in want["median_log10"].items():
            assert got["median_log10"][family] == pytest.approx(value, rel=1e-9, abs=1e-12)


def test_search_claims_cover_every_full_reading(small_search):
    data, _ = small_search
    claims = data["claims"]
    assert claims["readings"] == 4 * 2 ** 3 * 2
    for counts in claims["verdicts"].values():
        assert sum(counts.values()) == claims["readings"]
    # OISMC was not searched: its claims cannot be evaluated
    assert claims["verdicts"]["oismc-like-ismc"]["not evaluable"] == claims["readings"]


def test_search_gravity_floor(small_search):
    floor = small_search[0]["gravity_reference_eci"]
    assert floor["no-gravity"]["I"]["1"] == [0.0, 0.0]
    g1 = 2.5 * 9.81 * 0.5 * math.sin(0.7854) + 2 * 9.81 * 0.5 / 2 * math.sin(2 * 0.7854)
    assert floor["hanging"]["I"]["1"][0] == pytest.approx(g1**2 * 1.0, rel=1e-9)


def test_cli_writes_results_and_figure(tmp_path, capsys):
    argv = ["--vm", "--dt", "1e-3", "--horizons", "0.5", "1", "--controller", "lqrt",
            "--gravity", "as-printed", "hanging", "--variant", "appendix-ii", "--top", "2",
            "--out", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "The 2 closest readings - LQRT" in out and "Claims under every reading" in out
    assert "Gravity floor" in out and "outside the range of every reading" in out
    assert "Total ECI (N^2 m^2 s), ours over every reading" in out
    data = json.loads((tmp_path / "results.json").read_text())
    assert set(data) == {"config", "readings", "closest", "claims", "gravity_reference_eci", "spans",
                         "eci_ranges", "paper_eci_total", "runs"}
    assert (tmp_path / "readings_distance.png").stat().st_size > 10_000


@pytest.mark.parametrize("argv, needle", [
    (["--horizons", "0"], "--horizons must be finite and > 0, got '0'"),
    (["--dt", "1e-3", "--horizons", "0.0005"], "not a whole multiple of dt"),
    (["--gravity", "sideways"], "invalid choice: 'sideways'"),
    (["--variant", "paper"], "invalid choice: 'paper'"),
    (["--top", "0"], "--top: must be >= 1"),
    (["--model", "arm3", "--gravity", "as-printed"], "--model: the search scores distances"),
])
def test_cli_bad_input_exits_2_naming_the_argument(argv, needle, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert needle in capsys.readouterr().err
    assert not (tmp_path / "results.json").exists()


def test_cli_missing_convention_model_is_one_line(tmp_path, capsys):
    assert main(["--model", "arm3", "--gravity", "hanging", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "arm3_hanging" in err and "make derive" in err
    assert not (tmp_path / "results.json").exists()


def test_search_spans(small_search):
    data, _ = small_search
    spans = {row["key"]: row for row in data["spans"]["lqrt"]}
    assert len(spans) == 22
    eci = spans["I/link1/eci"]
    lqrt_eci = [r["eci"][0] for r in data["runs"] if r["controller"] == "lqrt" and r["case"] == "I"]
    assert (eci["min"], eci["max"]) == (min(lqrt_eci), max(lqrt_eci))
    assert eci["outside"] == (not eci["min"] <= eci["paper"] <= eci["max"])


def test_search_energy_ranges(small_search):
    data, _ = small_search
    lqrt = [r["eci_total"] for r in data["runs"] if r["controller"] == "lqrt" and r["case"] == "II"
            and r["gravity"] == "hanging"]
    assert data["eci_ranges"]["lqrt"]["hanging"]["II"] == [min(lqrt), max(lqrt)]
    assert data["paper_eci_total"]["lqrt"]["I"] == 118.75

"""The lean hand-written C of the 2-link arm (bench/c/lean_arm2.c) computes the engine's closed
loop: every law, every case of the paper, and a plant that differs from the law's model (a
payload), to the tolerance bench.lean_c states (it is not the engine's operation order, so
not bit for bit)."""
import numpy as np
import pytest

from bench.baselines.laws import law_from_controller
from bench.lean_c import (
    MEASURED_TOLERANCE,
    TOLERANCE,
    LeanLoop,
    agreement,
    lean_measured_like,
    lean_run_like,
    measures_agreement,
)
from sim.core.scenarios import paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.runs import design_controller


@pytest.fixture(scope="module")
def lean():
    with LeanLoop(("-O2",)) as loop:
        yield loop


@pytest.mark.parametrize("name", ["ismc", "lqrt", "oismc"])
def test_lean_c_matches_the_engine(arm2, tmp_path, lean, name):
    settings = SimulationSettings(dt=1e-4, duration=0.2)
    ctl = design_controller(name, arm2)
    sim = Simulator(arm2, ctl, settings, cache=tmp_path)
    law = law_from_controller(ctl, arm2)
    heavier = np.array(arm2.p, dtype=float)
    heavier[4] = 0.25                       # a payload the law's model does not have
    for case in paper_cases().values():
        for p in (None, heavier):
            inputs = sim.prepare(case.x0, reference_input(case), p=p)
            engine = sim.run(inputs)
            c = lean_run_like(lean, law, sim, inputs, record=True)
            got = agreement(engine, c, settings.dt)
            assert got["within_tolerance"], (name, case.name, got)
            # the run moved: the comparison is not of two states at rest
            assert np.ptp(engine.x[:, 0]) > 1e-3
            assert got["max_abs_dq_rad"] <= TOLERANCE["q_rad"]


def test_lean_c_rejects_bad_arguments(lean):
    with pytest.raises(ValueError, match="x0"):
        lean.run(0, np.zeros(3), np.ones(6), np.ones(6), np.zeros(8), np.zeros(6), 10, 1e-4)
    with pytest.raises(ValueError, match="rejected"):
        lean.run(5, np.zeros(4), np.ones(6), np.ones(6), np.zeros(8), np.zeros(6), 10, 1e-4)


@pytest.mark.parametrize("name", ["ismc", "lqrt", "oismc"])
def test_lean_c_with_every_measure_matches_the_engine(arm2, tmp_path, lean, name):
    """``lean_run_measured`` keeps every measure the engine keeps: each within
    MEASURED_TOLERANCE of the engine's (the counts equal), and its MSE and ECI those of the
    two-sum loop ``lean_run``."""
    settings = SimulationSettings(dt=1e-4, duration=0.2)
    ctl = design_controller(name, arm2)
    sim = Simulator(arm2, ctl, settings, cache=tmp_path)
    law = law_from_controller(ctl, arm2)
    heavier = np.array(arm2.p, dtype=float)
    heavier[4] = 0.25
    for case in paper_cases().values():
        for p in (None, heavier):
            inputs = sim.prepare(case.x0, reference_input(case), p=p)
            engine = sim.run(inputs, record=False).metrics
            measured = lean_measured_like(lean, law, sim, inputs)
            got = measures_agreement(engine, measured, MEASURED_TOLERANCE)
            assert got["within_tolerance"], (name, case.name, got)
            for rate in ("sign_change_rate", "reversal_rate"):  # counts: equal, not close
                np.testing.assert_array_equal(measured.chattering[rate], engine.chattering[rate])
            sums = lean_run_like(lean, law, sim, inputs)
            np.testing.assert_allclose(measured.mse, sums.e2 / (settings.steps + 1),
                                       rtol=1e-13)
            np.testing.assert_allclose(measured.eci, sums.u2 * settings.dt, rtol=1e-13)
            assert engine.completed and measured.completed


def test_lean_c_with_every_measure_stops_where_the_engine_diverges(arm2, tmp_path, lean):
    """With a divergence bound the step crosses (0.5 in rad and rad/s), both loops stop at
    the same step and report the same time."""
    settings = SimulationSettings(dt=1e-4, duration=0.5, divergence_bound=0.5)
    ctl = design_controller("lqrt", arm2)
    sim = Simulator(arm2, ctl, settings, cache=tmp_path)
    case = paper_cases()["I"]
    inputs = sim.prepare(case.x0, reference_input(case))
    engine = sim.run(inputs, record=False).metrics
    measured = lean_measured_like(lean, law_from_controller(ctl, arm2), sim, inputs)
    assert not engine.completed
    assert measured.status.diverged_at == engine.status.diverged_at
    assert 0 < engine.status.diverged_at < settings.duration


@pytest.mark.slow
def test_a_tiny_run_reports_the_study_loop_against_both_c(tmp_path):
    """``bench.lean_c.run`` on 10 ms runs: every method timed, the study's loop (regrouped on
    this arm) and the loop as derived both held to their tolerances, and the acceptance's
    ratio and verdict computed from the same numbers as the table."""
    from bench.lean_c import LIMIT, format_report, run

    res = run(duration=0.01, rounds=1, cache=tmp_path)
    ismc = res["laws"]["ismc"]
    assert all(r["engine_regroups"] for r in res["laws"].values())
    ns = ismc["ns_per_step"]
    measured = ns["lean C, every measure " + ismc["lean_measured_flags"]]
    assert ismc["engine_vs_lean_measured"] == ns["engine"] / measured > 0
    assert res["acceptance"] == {"ismc_vs_lean_measured": ismc["engine_vs_lean_measured"],
                                 "limit": LIMIT,
                                 "verdict": "PASS" if ismc["engine_vs_lean_measured"] <= LIMIT
                                 else "FAIL"}
    assert res["regrouped_within_tolerance"] and res["measured_within_tolerance"]
    assert ismc["derived_step_instructions"] != ismc["step_instructions"]
    report = format_report(res)
    assert f"(limit {LIMIT:g}x): {res['acceptance']['verdict']}" in report


def test_the_engine_order_c_refuses_a_regrouped_loop(arm2, tmp_path):
    """The engine-order C reproduces the loop as derived: handed the default (regrouped)
    simulator of this arm it says so instead of comparing two different loops."""
    from bench.baselines.c_loop import STUDY, CLoop

    ctl = design_controller("ismc", arm2)
    sim = Simulator(arm2, ctl, SimulationSettings(dt=1e-3, duration=0.01), mode="vm")
    case = paper_cases()["I"]
    with CLoop(("-O2",), STUDY) as loop, pytest.raises(ValueError, match="regroup=False"):
        loop.run_like(law_from_controller(ctl, arm2), sim, sim.prepare(case.x0,
                                                                      reference_input(case)))

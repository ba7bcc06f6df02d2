"""The benchmark's own claims and code paths, on tiny sizes (no timing is asserted): the
hand-written C reproduces the engine bit for bit, the large-arm hook says when it measured
nothing, and a tiny run fills every target and the generated section of docs/performance.md."""
from dataclasses import replace
from pathlib import Path

import pytest

from bench.agreement import compare_runs
from bench.baselines.c_loop import ROBUSTNESS, STUDY, CLoop
from bench.baselines.laws import law_from_controller
from bench.performance_page import END, PAGE, START, performance_section, update_page
from bench.report import evaluate_targets, format_report
from bench.runner import Options, run_benchmark
from bench.targets.large_arms import (
    NOT_MEASURED,
    large_arms_benchmark,
    measure_arm,
    urdf_unavailable,
)
from sim.core.scenarios import paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.perturbations import (
    PerturbationSettings,
    draw_samples,
    noise_record,
)
from sim.studies.common.runs import design_controller

REPO = Path(__file__).resolve().parent.parent
VERDICTS = {"PASS", "FAIL", "INCONCLUSIVE", "NOT MEASURED", "MEASURED", "N/A (quick)"}


@pytest.mark.parametrize("features", [STUDY, ROBUSTNESS], ids=["study", "robustness"])
def test_hand_written_c_reproduces_the_engine_bit_for_bit(arm2, tmp_path, features):
    """Trajectory, torques and every measure of each law and case; the robustness build with
    a perturbed plant (payload included), torque disturbances and noise."""
    settings = SimulationSettings(dt=1e-3, duration=0.5)
    sample = draw_samples(arm2, PerturbationSettings(), 1, 9)[0]
    noisy = features is ROBUSTNESS
    w = noise_record(PerturbationSettings(), sample.noise_seed, settings.steps, 2, settings.dt)
    with CLoop(("-O2",), features) as loop:
        for name in ("ismc", "lqrt", "oismc"):
            ctl = design_controller(name, arm2)
            sim = Simulator(arm2, ctl, settings, cache=tmp_path, exogenous=noisy, disturbance=noisy,
                            regroup=False)
            for case in paper_cases().values():
                extra = {"p": sample.p, "d": sample.d} if noisy else {}
                inputs = sim.prepare(case.x0, reference_input(case), **extra)
                engine = sim.run(inputs, w if noisy else None)
                c = loop.run_like(law_from_controller(ctl, arm2), sim, inputs,
                                  w=w if noisy else None, record=True)
                assert compare_runs(engine, c)["bitwise"], (name, case.name)


def test_large_arm_hook_reports_what_it_measured(tmp_path):
    result = large_arms_benchmark(0.01, 1, arms=[REPO / "generated" / "arm3"], cache=tmp_path)
    assert [r["arm"] for r in result["rows"][:2]] == ["arm2", "arm3"]
    assert all(r["scalar_ns_per_step"] > 0 for r in result["rows"][:2])
    reason = urdf_unavailable()
    if reason is not None:
        assert result["status"] == f"{NOT_MEASURED} ({reason})"
    else:
        assert result["status"] == "measured"
    row = measure_arm(REPO / "generated" / "arm3", "arm3", 0.01, 1, cache=tmp_path)
    assert row["joints"] == 3


def test_a_tiny_run_fills_every_target_and_the_performance_page(tmp_path, monkeypatch):
    import bench.targets.large_arms as large_arms

    # the URDF derivation is the hook test's; here it would only repeat a minute of SymPy
    monkeypatch.setattr(large_arms, "urdf_unavailable", lambda: "skipped in this test")
    opts = replace(Options(), quick=True, kernel_duration=0.01, kernel_rounds=1, kernel_pairs=2,
                   compare_durations=(0.01, 0.02), compare_rounds=1, help_rounds=1,
                   figures_rounds=1, figures_args=("--duration", "0.05", "--dt", "1e-3"),
                   floor_duration=0.01, floor_rounds=1, lanes_duration=0.01, lanes_rounds=1,
                   arms_duration=0.01, arms_rounds=1,
                   context_horizons=(("engine, CasADi VM (no compiler)", 0.001),
                                     ("NumPy RK4 loop", 0.001), ("SciPy solve_ivp RK45", 0.0002),
                                     ("python-control input_output_response", 0.0002)),
                   long=False)
    results = run_benchmark(opts)
    failed = {k: v["error"] for k, v in results.items() if isinstance(v, dict) and "error" in v}
    assert not failed, failed
    results.update(benchmark_wall_s=1.0, command="python -m bench (test)",
                   machine={"cpu": "test", "cpu_count": 2})
    results["targets"] = evaluate_targets(results)
    assert {t["target"] for t in results["targets"]} >= {"1a", "1b", "2", "3a", "3b", "5"}
    assert all(t["verdict"] in VERDICTS for t in results["targets"])
    measured = {t["target"] for t in results["targets"] if t["value"] is not None}
    assert measured >= {"1a", "1b", "1c", "1e", "2", "3a", "3b", "3c"}
    assert results["kernel"]["agreement"]["bitwise"] == 9
    assert "Targets (issues 14 and 23)" in format_report(results)
    assert {t["target"] for t in results["targets"]} >= {"23.1a", "23.1d", "23.2a", "23.2b"}
    assert measured >= {"23.2a"}
    wf = results["with_figures"]
    assert not wf["failed"] and all(wf[k]["cpu"] > 0 for k in ("cold", "report"))

    page = tmp_path / "performance.md"
    page.write_text(f"# title\n\nbefore\n{START}\nthe stale section\n{END}\nafter\n")
    update_page(results, page)
    text = page.read_text()
    assert text.startswith("# title\n\nbefore\n") and text.endswith(f"{END}\nafter\n")
    assert "the stale section" not in text and performance_section(results) in text
    assert "| target (issue 14; 23.x: issue 23) | measured | target | verdict |" in text
    assert "| whole process | wall (per machine) | CPU (per core) | CPU / wall |" in text


def test_the_performance_page_holds_the_generated_section():
    """``python -m bench`` rewrites docs/performance.md between its markers: both are there,
    once each, in order, and the section holds the lines bench/results.json gives (in any
    order: results.json is written with sorted keys, so rows a live run lists in its own
    order come back sorted)."""
    import json

    text = PAGE.read_text()
    assert PAGE == REPO / "docs" / "performance.md"
    assert text.count(START) == 1 and text.count(END) == 1 and text.index(START) < text.index(END)
    results = json.loads((REPO / "bench" / "results.json").read_text())
    section = text.split(START, 1)[1].split(END, 1)[0]
    assert sorted(section.strip().splitlines()) == \
        sorted(performance_section(results).strip().splitlines())
    readme = (REPO / "README.md").read_text()
    assert START not in readme and END not in readme, "the README links to the page instead"


def test_the_regroup_benchmark_counts_and_times_both_forms():
    """``bench.regroup`` on the 2-link arm (10 ms runs): the rule's counts and verdict,
    both forms timed, and the default's time against the faster form's."""
    from bench.regroup import format_report, run

    res = run(("arm2",), duration=0.01, rounds=1)
    row = res["models"]["arm2"]
    assert row["regroup_pays"] and row["operations_as_derived"] == row["operations_regrouped"]
    ns = row["ns_per_step"]
    assert set(ns) == {"as derived", "regrouped"} and min(ns.values()) > 0
    assert row["default_vs_faster"] == ns["regrouped"] / min(ns.values())
    assert row["time_ratio"] == ns["regrouped"] / ns["as derived"]
    assert 0 < row["max_abs_x_difference"] < 1e-12
    assert 0 < row["decision_s"] < 60
    assert "arm2" in format_report(res)


@pytest.mark.parametrize("argv, flag", [(["--duration", "0"], "--duration"),
                                        (["--rounds", "0"], "--rounds"),
                                        (["--arms", "kuka"], "--arms"),
                                        (["--out", str(REPO)], "--out"),
                                        (["--out", ""], "--out"),
                                        (["--out", str(REPO / "README.md" / "x.json")],
                                         "--out")])
def test_the_regroup_benchmark_refuses_bad_arguments(argv, flag, capsys):
    from bench.regroup import main

    with pytest.raises(SystemExit) as done:
        main(argv)
    assert done.value.code == 2 and flag in capsys.readouterr().err


def test_loops_as_derived_makes_the_default_simulators_run_as_derived(arm2):
    """Within the block a simulator built without ``regroup`` (a study's own, here the
    robustness study's) runs the model as derived, as the engine-order C does; an explicit
    choice still holds, and the default comes back after it."""
    from bench.baselines.c_loop import loops_as_derived
    from sim.studies.robustness import run as robustness
    from sim.studies.robustness.spec import RobustnessSpec

    ctl = design_controller("ismc", arm2)
    settings = SimulationSettings(dt=1e-3, duration=0.01)
    spec = RobustnessSpec(dt=1e-3, duration=0.01, samples=1, lanes="off")
    robustness._simulator.cache_clear()
    try:
        with loops_as_derived():
            assert not Simulator(arm2, ctl, settings, mode="vm").options.regroup
            assert Simulator(arm2, ctl, settings, mode="vm", regroup=True).options.regroup
            assert not robustness._simulator(spec, "ismc").options.regroup
    finally:
        robustness._simulator.cache_clear()
    assert Simulator(arm2, ctl, settings, mode="vm").options.regroup


@pytest.mark.parametrize("module", ["bench.lean_c", "bench.arm_loops", "bench.placement",
                                    "bench.derivation", "bench.instructions", "bench.urdf"])
def test_every_published_benchmark_checks_its_out_before_running(module, tmp_path, capsys):
    """``--out`` naming a folder exits 2 with one line naming the flag, before any work."""
    import importlib

    with pytest.raises(SystemExit) as done:
        importlib.import_module(module).main(["--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert done.value.code == 2 and "argument --out:" in err[-1] and "is a folder" in err[-1]

"""`python -m sim.compare` end to end on a short horizon, and its bad-input handling."""
import json

import numpy as np
import pytest

from sim.compare import main

SHORT = ["--duration", "0.5", "--dt", "1e-3"]


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    assert main([*SHORT, "--out", str(out)]) == 0
    return out


def test_results_json_layout(short_run):
    data = json.loads((short_run / "results.json").read_text())
    assert set(data) >= {"config", "runs", "paper", "claims", "closest_reading"}
    assert data["config"]["dt"] == 1e-3 and data["config"]["duration"] == 0.5
    controllers = data["config"]["controllers"]  # by default the paper's laws, then any others
    assert controllers[:3] == ["ismc", "oismc", "lqrt"]
    assert len(data["runs"]) == 3 * len(controllers)  # one run per case and controller
    run = next(r for r in data["runs"] if r["case"] == "II" and r["controller"] == "ismc")
    assert run["variant"] == "paper" and run["trajectory"] == "trajectories/II_ismc.npz"
    assert len(run["mse"]) == 2 and len(run["eci"]) == 2
    assert run["eci_total"] == pytest.approx(sum(run["eci"]))
    assert set(run["step"]) == {"link1"}  # only the link with a step
    assert set(run["step"]["link1"]) == {"rise_time", "settling_time", "overshoot", "undershoot",
                                         "steady_state_error"}
    case1 = next(r for r in data["runs"] if r["case"] == "I" and r["controller"] == "lqrt")
    assert set(case1["step"]) == {"link1", "link2"}
    assert {c["verdict"] for c in data["claims"]} <= {"reproduced", "partly reproduced",
                                                      "not reproduced", "not evaluable"}
    assert len(data["claims"]) == 10


def test_trajectory_files(short_run):
    with np.load(short_run / "trajectories" / "III_oismc.npz") as d:
        assert d["t"].shape == (501,) and d["q"].shape == (501, 2) and d["dq"].shape == (501, 2)
        assert d["q_ref"].shape == (501, 2) and d["u"].shape == (500, 2)
        np.testing.assert_allclose(d["q"][0], [np.pi / 2, 0.0])  # the sine link starts at pi/2
        np.testing.assert_allclose(d["q_ref"][:, 0], 0.7854 * np.sin(d["t"]))


def test_figures_written(short_run):
    for name in ["fig5_case1_step_response.png", "fig6_tracking.png", "fig7_mse.png",
                 "fig8_control_inputs.png", "fig9_eci.png"]:
        assert (short_run / name).stat().st_size > 10_000, name


def test_runs_are_deterministic(short_run, tmp_path):
    assert main([*SHORT, "--out", str(tmp_path), "--no-plots"]) == 0
    assert (tmp_path / "results.json").read_bytes() == (short_run / "results.json").read_bytes()


def test_diverging_variant_is_reported_and_others_complete(tmp_path, capsys):
    assert main([*SHORT, "--out", str(tmp_path), "--no-plots", "--controller", "oismc", "ismc",
                 "--variant", "oismc-eq9-sign"]) == 0
    out = capsys.readouterr().out
    data = json.loads((tmp_path / "results.json").read_text())
    bad = [r for r in data["runs"] if r["error"]]
    assert {r["controller"] for r in bad} == {"oismc"} and len(bad) == 3
    assert all("oismc diverged in case" in r["error"] and "at t = " in r["error"] for r in bad)
    assert all(r["mse"] is None for r in bad)
    for r in bad:  # the samples up to the divergence are kept, for the figures
        when = float(r["error"].split("at t = ")[1].split(" s")[0])
        with np.load(tmp_path / r["trajectory"]) as d:
            assert d["t"][-1] == pytest.approx(when, abs=2e-3) and d["t"][-1] < 0.5
            assert not (np.abs(d["q"][:-1]) > 100).any()
    assert all(r["mse"] is not None for r in data["runs"] if r["controller"] == "ismc")
    assert "oismc diverged in case I at t = " in out


def test_figures_survive_a_study_where_every_run_diverges(tmp_path):
    assert main([*SHORT, "--out", str(tmp_path), "--controller", "oismc",
                 "--variant", "oismc-eq9-sign"]) == 0
    data = json.loads((tmp_path / "results.json").read_text())
    assert all(r["error"] for r in data["runs"])
    for name in ["fig5_case1_step_response_oismc-eq9-sign.png", "fig7_mse_oismc-eq9-sign.png",
                 "fig9_eci_oismc-eq9-sign.png"]:
        assert (tmp_path / name).stat().st_size > 5_000, name
    assert not list(tmp_path.glob(".*tmp*")), "temporary files left behind"


def test_several_variants_are_ranked(tmp_path, capsys):
    assert main([*SHORT, "--out", str(tmp_path), "--no-plots", "--controller", "ismc",
                 "--variant", "paper", "ismc-inertia+ismc-zero-start"]) == 0
    out = capsys.readouterr().out
    assert "Distance to the paper" in out and "<- closest" in out
    assert (tmp_path / "trajectories" / "I_ismc_ismc-inertia+ismc-zero-start.npz").exists()


@pytest.mark.parametrize("argv, needle", [
    (["--case", "IV"], "invalid choice: 'IV'"),
    (["--controller", "pid"], "invalid choice: 'pid'"),
    (["--variant", "bogus"], "unknown reading 'bogus'; choose from"),
    (["--dt", "0"], "--dt must be finite and > 0, got '0'"),
    (["--dt=-1e-4"], "--dt must be finite and > 0"),
    (["--duration", "0"], "--duration must be finite and > 0"),
    (["--duration", "nan"], "--duration must be finite and > 0, got 'nan'"),
    (["--duration", "inf"], "--duration must be finite and > 0"),
    (["--dt", "2", "--duration", "1"], "--dt: 2.0 s must not exceed --duration 1.0 s"),
    (["--dt", "3e-4", "--duration", "1e-3"], "whole multiple"),
])
def test_bad_input_exits_2_naming_the_argument(argv, needle, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert needle in capsys.readouterr().err
    assert not (tmp_path / "results.json").exists()


def test_choices_are_listed(capsys, tmp_path):
    with pytest.raises(SystemExit):
        main(["--controller", "pid", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert "ismc" in err and "oismc" in err and "lqrt" in err


def test_second_edition_claims_and_unsettled_marks_are_printed(tmp_path, capsys):
    assert main([*SHORT, "--out", str(tmp_path), "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "Claims of the paper (second edition)" in out
    assert "scope:" in out and "criterion:" in out and "paper's tables" in out
    # in 0.5 s LQRT settles on neither link: its e_ss is marked, and accuracy is not judged
    assert "* not settled within 0.5 s" in out
    data = json.loads((tmp_path / "results.json").read_text())
    accuracy = next(c for c in data["claims"] if c["id"] == "accuracy-lqrt")
    assert accuracy["verdict"] == "not evaluable" and "has not settled" in accuracy["reason"]
    assert {"scope", "items", "reason", "paper_items"} <= set(accuracy)

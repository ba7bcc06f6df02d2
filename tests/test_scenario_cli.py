"""``--scenario FILE`` on the studies: a file's cases run end to end, through the reference
stream where they are not sines or steps; a bad file, a bad case or a reference beyond a
limit exits 2 with one line before anything runs."""
import json
from pathlib import Path

import numpy as np
import pytest

from sim.core.model import load_model
from sim.core.scenario_file import load_scenarios
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.runs import design_controller

ROOT = Path(__file__).resolve().parent.parent
POINTS = ROOT / "scenarios" / "arm2_points.toml"


def _refused(main, argv, capsys) -> str:
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err.strip()
    assert exit_.value.code == 2 and len(err.splitlines()) == 1, err
    return err


def _ct_error(case, arm2, dt, duration=8.5):
    sim = Simulator(arm2, design_controller("computed_torque", arm2),
                    SimulationSettings(dt=dt, duration=duration), reference_stream=True)
    traj = sim.simulate(case.x0, case)
    assert traj.status.completed
    return np.abs(traj.q - case.reference_angles(traj.t)).max()


def test_computed_torque_follows_via_points_to_first_order_in_dt():
    """On a plant equal to its model, computed torque cancels the dynamics but for the torque
    held over each step: started on the reference at rest, the error is the hold's, O(dt)
    (1.2e-4 rad at 1 ms, measured), halving with dt, only if the stream gives the right
    q_r, dq_r and ddq_r. Without the feedforward acceleration the error is 40 times larger."""
    arm2 = load_model("arm2")
    case = load_scenarios(POINTS, arm2).cases["pick"]
    assert case.streamed and np.all(np.ptp(case.reference_angles(np.linspace(0, 8, 801)),
                                           axis=0) > 0.5)
    coarse, fine = _ct_error(case, arm2, 1e-3), _ct_error(case, arm2, 5e-4)
    assert coarse < 2e-4 and 1.8 < coarse / fine < 2.2, (coarse, fine)

    class NoAcceleration:  # the same case with ddq_r = 0 in the stream
        streamed, references, name, x0 = True, case.references, case.name, case.x0

        def sample(self, t):
            q, dq, ddq = case.sample(t)
            return q, dq, 0 * ddq

        def reference_angles(self, t):
            return case.reference_angles(t)

    assert _ct_error(NoAcceleration(), arm2, 1e-3) > 40 * coarse


def test_compare_runs_a_scenario_file(tmp_path, capsys):
    from sim.compare import main

    assert main(["--scenario", str(POINTS), "--duration", "1", "--no-plots",
                 "--out", str(tmp_path / "r")]) == 0
    data = json.loads((tmp_path / "r" / "results.json").read_text())
    assert data["config"]["cases"] == ["pick", "sweep"]
    assert data["config"]["scenario_file"] == str(POINTS)
    assert data["config"]["duration"] == 1.0 and data["claims"] == [] and data["paper"] is None
    assert "scenario file" in data["claims_not_evaluated"]
    assert {r["case"] for r in data["runs"]} == {"pick", "sweep"}
    assert all(r["error"] is None for r in data["runs"])
    assert "no Case I among the cases of" in capsys.readouterr().out


def test_the_files_duration_applies_unless_typed(tmp_path):
    from sim.compare import main

    short = tmp_path / "s.toml"
    short.write_text(POINTS.read_text().replace("duration = 10.0", "duration = 0.5"))
    assert main(["--scenario", str(short), "--case", "sweep", "--no-plots", "--controller",
                 "ismc", "--out", str(tmp_path / "r")]) == 0
    data = json.loads((tmp_path / "r" / "results.json").read_text())
    assert data["config"]["duration"] == 0.5 and data["config"]["cases"] == ["sweep"]


@pytest.mark.parametrize("edit, flag, reason", [
    (lambda t: t.replace('kind = "points"', 'kind = "spline"', 1), "--scenario",
     "unknown kind 'spline'"),
    (lambda t: t.replace("times = [0.0, 2.0, 5.0, 8.0]", "times = [0.0, 5.0, 2.0, 8.0]", 1),
     "--scenario", "increase"),
    (lambda t: t, "--case", "invalid choice: 'I'"),
])
def test_a_bad_file_or_case_exits_2_with_one_line(tmp_path, capsys, edit, flag, reason):
    from sim.compare import main

    path = tmp_path / "bad.toml"
    path.write_text(edit(POINTS.read_text()))
    argv = ["--scenario", str(path), "--out", str(tmp_path / "r")]
    if flag == "--case":
        argv += ["--case", "I"]
    err = _refused(main, argv, capsys)
    assert f"argument {flag}" in err and reason in err
    assert not (tmp_path / "r").exists()


def test_robustness_streams_each_case_into_the_lanes_as_one_at_a_time(tmp_path):
    """With a streamed scenario the lanes (exact) give every run what the scalar engine does."""
    from sim.robustness import main

    out = {}
    for lanes in ("exact", "off"):
        assert main(["--scenario", str(POINTS), "--samples", "3", "--duration", "0.3",
                     "--lanes", lanes, "--no-plots", "--quiet", "--controller", "ismc", "oismc",
                     "--out", str(tmp_path / lanes)]) == 0
        out[lanes] = json.loads((tmp_path / lanes / "robustness.json").read_text())
    assert out["exact"]["config"]["scenario_file"] == str(POINTS)
    assert out["exact"]["runs"] == out["off"]["runs"]


def test_a_recording_shorter_than_the_run_is_refused_before_it_starts(tmp_path, capsys):
    """A file without a duration is checked over the study's horizon (10 s by default), so a
    2 s recording is refused up front; with --duration 1 it runs."""
    from sim.compare import main

    t = np.arange(0, 2.001, 0.01)
    (tmp_path / "rec.csv").write_text("t,q_joint1\n" + "\n".join(
        f"{v:.3f},{0.2 * np.sin(v):.9f}" for v in t) + "\n")
    (tmp_path / "rec.toml").write_text('[[case]]\nname = "rec"\n[case.joints.joint1]\n'
                                       'kind = "recorded"\nfile = "rec.csv"\n'
                                       '[case.joints.joint2]\nkind = "hold"\n')
    err = _refused(main, ["--scenario", str(tmp_path / "rec.toml"), "--out",
                          str(tmp_path / "r")], capsys)
    assert "--scenario" in err and "rec.csv" in err
    assert main(["--scenario", str(tmp_path / "rec.toml"), "--duration", "1", "--no-plots",
                 "--controller", "ismc", "--quiet", "--out", str(tmp_path / "r")]) == 0

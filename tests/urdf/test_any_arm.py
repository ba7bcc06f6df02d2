"""Control on any arm (issue 20): per-arm designs, cases within the limits, the stability check.

The check's prediction is tested where it claims one (laws without switching terms): at a
step just below the largest stable step the run completes, at twice it the run diverges.
"""
import math

import numpy as np
import pytest

from sim.controllers import default_names, names, paper_names
from sim.core.model import load_model
from sim.core.scenarios import arm_cases, cases_for, design_pose, paper_cases
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.preflight import check_laws
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller

LINEAR_LAWS = ("oismc", "lqrt", "computed_torque")
PAPER = resolve_reading("paper")


@pytest.fixture(scope="module")
def ur5(urdf_models):
    return load_model(urdf_models / "ur5")


def test_the_paper_arm_keeps_the_paper_and_other_arms_get_every_law(arm2, ur5):
    assert default_names(arm2) == paper_names() == ["ismc", "oismc", "lqrt"]
    assert default_names(ur5) == names() and len(names()) == 5
    from sim.studies.common.runs import controller_settings, per_arm

    assert not per_arm(arm2, PAPER) and per_arm(ur5, PAPER)
    assert not per_arm(ur5, resolve_reading("paper-gains"))
    assert controller_settings("lqrt", PAPER, ur5).weights == "bandwidth"
    assert controller_settings("ismc", PAPER, ur5).switching_scale == "identity"
    assert controller_settings("lqrt", PAPER).weights == "uniform"
    paper_gain = design_controller("lqrt", arm2).gains["K"]
    assert np.array_equal(design_controller("lqrt", arm2, resolve_reading("paper-gains")).gains["K"],
                          paper_gain)
    assert cases_for(arm2) == paper_cases(2)


@pytest.mark.parametrize("arm", ["ur5", "panda", "panda_finger"])
def test_the_default_cases_stay_inside_every_limit(urdf_models, arm):
    model = load_model(urdf_models / arm)
    limits = model.limits
    t = np.linspace(0, 10, 2001)
    q0 = design_pose(model)
    for case in arm_cases(model).values():
        np.testing.assert_array_equal(case.q0, q0)
        q = case.reference_angles(t)
        assert np.all(q >= np.array(limits.lower) - 1e-12) and np.all(q <= np.array(limits.upper) + 1e-12)
        rate = np.abs(np.diff(q, axis=0)) / np.diff(t)[:, None]
        assert np.all(rate <= np.array(limits.velocity) / 2 + 1e-9)
        assert case.step_links, "every case steps at least one joint"


@pytest.mark.parametrize("arm", ["arm2", "ur5"])
@pytest.mark.parametrize("law", LINEAR_LAWS)
def test_the_check_predicts_the_largest_stable_step(request, arm, law):
    model = request.getfixturevalue(arm)
    (report,) = check_laws(model, [law], PAPER, SimulationSettings(dt=1e-4, duration=1.0))
    limit = report.largest_stable_dt
    assert report.numerically_stable and math.isfinite(limit) and limit > 1e-4
    case = cases_for(model)["I"]
    outcome = {}
    for factor in (0.8, 2.0):
        dt = factor * limit
        settings = SimulationSettings(dt=dt, duration=600 * dt)
        sim = Simulator(model, design_controller(law, model), settings, mode="vm")
        outcome[factor] = sim.simulate(case.x0, case, record=False).status.completed
    assert outcome == {0.8: True, 2.0: False}, f"{law} on {arm}: limit {limit:.4g} s"


def test_a_step_that_would_blow_up_is_refused_with_the_limit(tmp_path, capsys):
    from sim.compare import main

    with pytest.raises(SystemExit) as exit_:
        main(["--dt", "0.01", "--duration", "0.1", "--controller", "lqrt", "--out",
              str(tmp_path / "r")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "lqrt on arm2 is numerically unstable at dt = 0.01 s" in err[0]
    assert "stable for dt <= 0.00497 s" in err[0] and "--force" in err[0]
    assert not (tmp_path / "r").exists()
    assert main(["--dt", "0.01", "--duration", "0.1", "--controller", "lqrt", "--force",
                 "--no-plots", "--quiet", "--out", str(tmp_path / "r")]) == 0


def test_check_prints_every_law(capsys, urdf_models):
    from sim.cli.check import main

    assert main(["--model", str(urdf_models / "ur5")]) == 0
    out = capsys.readouterr().out
    for law in names():
        assert law in out
    assert "largest stable dt" in out and "stable" in out
    assert main(["--model", str(urdf_models / "ur5"), "--dt", "0.5"]) == 1
    assert "REFUSED" in capsys.readouterr().out


def test_figures_of_a_six_joint_arm_are_a_grid(urdf_models, tmp_path):
    """Joints wrap onto rows of at most four panels (not one row of six), and every PNG of
    the study is drawn."""
    from PIL import Image

    from sim.compare import main
    from sim.studies.paper.figures import PANEL_COLUMNS

    out = tmp_path / "r"
    assert main(["--model", str(urdf_models / "ur5"), "--duration", "0.2", "--dt", "1e-3",
                 "--controller", "computed_torque", "lqrt", "--quiet", "--out", str(out)]) == 0
    dpi, inch = 110, 5.5  # save_figure's dpi; a panel's width (in)
    width, height = Image.open(out / "fig8_control_inputs.png").size
    step_width, step_height = Image.open(out / "fig5_case1_step_response.png").size
    assert PANEL_COLUMNS == 4 and width == step_width == round(4 * inch * dpi)  # not 6 panels
    assert step_height == round(2 * 4 * dpi)  # six joints: two rows of 4 in
    assert height == round(3 * 2 * 3.2 * dpi)  # three cases, two rows each
    assert (out / "report.html").is_file() and (out / "arm_case1.gif").is_file()

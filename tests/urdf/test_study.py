"""The study, robustness and tuning run on a URDF arm given by its generated folder."""
import json

import numpy as np
import pytest

from sim.cli import robustness, tune
from sim.compare import main as compare
from sim.core.linearisation import operating_point_model
from sim.core.model import load_model
from sim.studies.common.perturbations import PerturbationSettings, draw_samples

SHORT = ["--duration", "0.2", "--dt", "1e-3"]


def test_load_by_path_names_joints_limits_and_friction(urdf_models):
    ur5 = load_model(str(urdf_models / "ur5"))
    assert ur5.name == "ur5" and ur5.n == 6
    assert ur5.joint_names == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                               "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    np.testing.assert_array_equal(ur5.limits.effort, [150, 150, 150, 28, 28, 28])
    np.testing.assert_array_equal(ur5.limits.lower[2:3], [-3.14159265359])
    assert ur5.limits.units["effort"] == ["N m"] * 6
    np.testing.assert_array_equal(ur5.friction(np.ones(6)), np.zeros(6))  # URDF: 0
    panda = load_model(urdf_models / "panda")
    np.testing.assert_allclose(panda.friction(np.full(7, 2.0)), np.full(7, 0.006))  # damping 0.003
    finger = load_model(urdf_models / "panda_finger")
    assert finger.limits.units["position"][-1] == "m" and finger.limits.upper[-1] == 0.04
    arm2 = load_model("arm2")
    assert arm2.joint_names == ["joint1", "joint2"] and np.all(np.isinf(arm2.limits.effort))
    np.testing.assert_array_equal(arm2.friction([1.0, -1.0]), [0.0, 0.0])


def test_design_model_is_taken_at_an_equilibrium(urdf_models):
    """x* = [0, 0], u* = G(0): f(x*, u*) = 0 and A is the Jacobian there (gravity stiffness)."""
    ur5 = load_model(urdf_models / "ur5")
    linear = operating_point_model(ur5)
    x, u = np.zeros(12), ur5.G(np.zeros(6))
    np.testing.assert_allclose(ur5.f(x, u), np.zeros(12), atol=1e-12)
    np.testing.assert_array_equal(linear.A, ur5.A(x, u))
    assert np.abs(linear.A[6:, :6]).max() > 0.1  # gravity enters A for a real arm
    arm2 = load_model("arm2")  # the planar arms' point: A does not depend on u there
    np.testing.assert_array_equal(operating_point_model(arm2).A, arm2.A(np.zeros(4), np.zeros(2)))


def test_perturbations_scale_mass_scales_and_draw_the_payload(urdf_models):
    ur5 = load_model(urdf_models / "ur5")
    samples = draw_samples(ur5, PerturbationSettings(), 20, seed=0)
    p = np.array([s.p for s in samples])
    kinds = np.array(ur5.parameter_kinds)
    scales = p[:, kinds == "mass_scale"]
    assert np.all((scales >= 0.8) & (scales <= 1.2)) and scales.std() > 0.05
    assert np.all((p[:, kinds == "payload"] >= 0) & (p[:, kinds == "payload"] <= 1))
    np.testing.assert_array_equal(p[:, kinds == "gravity"], 9.81)
    np.testing.assert_array_equal(p[:, np.isin(kinds, ["viscous", "coulomb"])], 0.0)


def test_compare_runs_ismc_lqrt_oismc_on_ur5(urdf_models, tmp_path):
    assert compare(["--model", str(urdf_models / "ur5"), *SHORT, "--no-plots",
                    "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "results.json").read_text())
    controllers = data["config"]["controllers"]  # the paper's laws, and any others by default
    assert data["config"]["model"] == "ur5" and controllers[:3] == ["ismc", "oismc", "lqrt"]
    assert len(data["runs"]) == 3 * len(controllers)
    for run in data["runs"]:
        assert (run["mse"] is not None and len(run["mse"]) == 6) or run["error"]


def test_robustness_and_tune_run_on_ur5(urdf_models, tmp_path, capsys):
    folder = str(urdf_models / "ur5")
    assert robustness.main(["--model", folder, "--samples", "2", "--case", "I", "--controller",
                            "lqrt", "--phi", "--no-plots", *SHORT,
                            "--out", str(tmp_path / "rob")]) == 0
    data = json.loads((tmp_path / "rob" / "robustness.json").read_text())
    assert len(data["runs"]["lqrt"]["I"]) == 2 and len(data["samples"][0]["p"]) == 6 + 2 + 18
    assert tune.main(["--model", folder, "--maxiter", "1", "--popsize", "1", "--samples", "1",
                      *SHORT, "--no-plots", "--out", str(tmp_path / "tune")]) == 0
    assert json.loads((tmp_path / "tune" / "tune.json").read_text())["evaluations"] > 0


def test_a_missing_model_folder_exits_2_naming_model(tmp_path, capsys):
    missing = str(tmp_path / "nowhere")
    for main, extra in ((robustness.main, ["--samples", "1"]), (tune.main, []), (compare, [])):
        with pytest.raises(SystemExit) as exit_info:
            main(["--model", missing, *extra])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "argument --model: no generated model at" in err[0]


def test_a_diverging_run_on_ur5_is_reported_not_raised(urdf_models, tmp_path, capsys):
    """OISMC with eq. (9)'s sign of e is positive feedback: it diverges on UR5 too."""
    assert compare(["--model", str(urdf_models / "ur5"), "--variant", "oismc-eq9-sign",
                    "--controller", "oismc", "ismc", "--case", "I", "--duration", "2", "--dt",
                    "1e-3", "--no-plots", "--out", str(tmp_path)]) == 0
    runs = {r["controller"]: r for r in json.loads((tmp_path / "results.json").read_text())["runs"]}
    assert "oismc diverged in case I at t =" in runs["oismc"]["error"]
    assert runs["ismc"]["error"] is None and len(runs["ismc"]["mse"]) == 6


def test_appendix_ii_is_refused_for_a_two_joint_urdf_arm(urdf_models, tmp_path, capsys):
    """paper_arm2 has two joints but no printed hand linearisation (only generated/arm2 does)."""
    try:
        compare(["--model", str(urdf_models / "paper_arm2"), "--variant", "appendix-ii",
                 "--out", str(tmp_path)])
    except SystemExit as exit_info:
        assert exit_info.code == 2
    else:
        raise AssertionError("no exit")
    assert "Appendix II" in capsys.readouterr().err


def test_the_encoder_quantises_revolute_joints_and_reads_prismatic_ones_exactly(urdf_models,
                                                                              tmp_path):
    """Counts are per revolution: the Panda's finger (m) gets resolution 0 (exact), its arm's
    joints 2 pi / counts; and the study runs on it with that profile."""
    from sim.engine.hardware import HardwareProfile
    from sim.engine.layout import hardware_layout

    finger = load_model(urdf_models / "panda_finger")
    units = finger.limits.units["position"]
    hw = HardwareProfile(encoder_counts=4096, period=1e-3).inputs(finger.n, 1e-4, None, units)
    resolution = hw[hardware_layout(finger.n).slice("resolution")]
    assert units[-1] == "m" and resolution[-1] == 0.0
    np.testing.assert_array_equal(resolution[:-1], np.full(finger.n - 1, 2 * np.pi / 4096))
    (tmp_path / "enc.toml").write_text("[sensor]\nencoder_counts = 4096\n")
    assert compare(["--model", str(urdf_models / "panda_finger"), *SHORT, "--case", "I",
                    "--controller", "lqrt", "--no-plots", "--quiet", "--hardware",
                    str(tmp_path / "enc.toml"), "--out", str(tmp_path / "out")]) == 0

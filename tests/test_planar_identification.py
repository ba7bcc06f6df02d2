"""``armctl excite`` and ``armctl identify --model arm2`` end to end on a planar arm: a true
arm unlike the model (:mod:`bench.identification_data`: masses +-10-20 %, centres of mass
moved 1-2 cm, a 1 kg payload, friction, armature), 20 s of 1 kHz data along the designed
trajectory with 0.2 N m torque noise and 18-bit encoders, checked on 10 s along another.
The identified folder is a chain model of the arm's URDF, which ``armctl compare`` runs.
"""
import json

import numpy as np
import pytest

from bench.identification_data import record, true_parameters, write_csv
from sim.cli.identification.excite import main as excite
from sim.cli.identification.identify import main as identify
from sim.core.model import load_model
from sim.identification.base import base_parameters, random_states
from sim.identification.excitation import ExcitationSettings, design_excitation
from sim.identification.regressor import regressor_of

NOISE = 0.2  # N m


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    model = load_model("arm2")
    regressor = regressor_of(model)
    base = base_parameters(regressor)
    excitation = design_excitation(regressor, base, ExcitationSettings(candidates=3,
                                                                       iterations=2))
    pi = true_parameters(model)
    root = tmp_path_factory.mktemp("planar_identification")
    t, q, tau, _ = record(regressor, excitation.trajectory, 20.0, pi, torque_noise=NOISE)
    write_csv(root / "fit.csv", model.joint_names, t, q, tau)
    t, q, tau, tau_true = record(regressor, excitation.random_trajectory, 10.0, pi,
                                 torque_noise=NOISE, seed=9)
    write_csv(root / "held.csv", model.joint_names, t, q, tau)
    out = root / "arm2_identified"
    assert identify([str(root / "fit.csv"), "--validate", str(root / "held.csv"), "--model",
                     "arm2", "--out", str(out), "--no-plots", "--quiet"]) == 0
    noise_floor = np.sqrt(((tau - tau_true) ** 2).mean(axis=0))
    return model, base, pi, out, json.loads((out / "identification.json").read_text()), \
        noise_floor


def test_held_out_rms_within_1_2_noise_floors(identified):
    *_, record_, noise_floor = identified
    (held,) = record_["validation"]
    for name in ("consistent", "WLS"):
        ratio = np.array(held[name]["rms"]) / noise_floor
        assert ratio.max() <= 1.2, f"{name}: RMS / noise floor {ratio.round(3)}"
    assert (np.array(held["URDF"]["rms"]) / noise_floor).min() > 3


def test_true_base_parameters_within_three_sd(identified):
    _, base, pi, _, record_, _ = identified
    z = np.array([(b["wls"] - t) / b["wls_sd"]
                  for b, t in zip(record_["base_parameters"], base.of(pi))])
    assert np.abs(z).max() <= 3, f"largest |z| {np.abs(z).max():.2f}"


def test_identified_folder_is_a_physical_model_of_the_same_joints(identified):
    model, _, _, out, record_, _ = identified
    assert min(record_["consistency"]["consistent_min_pseudo_inertia_eigenvalue"]) > 0
    ident = load_model(out)
    assert ident.joint_names == model.joint_names and ident.n == model.n
    pi = np.asarray(ident.functions["pi"](ident.p)).ravel()
    np.testing.assert_allclose(pi, [p["consistent"] for p in record_["standard_parameters"]],
                               rtol=1e-9, atol=1e-12)
    q, _, _ = random_states(ident, 10_000, seed=12)
    M = np.asarray(ident.functions["M"].map(10_000)(q.T, np.repeat(ident.p[:, None], 10_000, 1)))
    assert np.linalg.eigvalsh(M.reshape(2, 10_000, 2).transpose(1, 0, 2)).min() > 0


def test_studies_run_on_the_identified_planar_arm(identified, tmp_path, capsys):
    """``armctl compare`` and ``armctl check`` take the identified folder as any model."""
    from sim.cli.check import main as check
    from sim.compare import main as compare

    out = identified[3]
    assert compare(["--model", str(out), "--case", "I", "--controller", "computed_torque",
                    "--duration", "0.5", "--no-plots", "--quiet",
                    "--out", str(tmp_path / "res")]) == 0
    assert (tmp_path / "res" / "results.json").is_file()
    capsys.readouterr()
    assert check(["--model", str(out)]) == 0
    assert "computed_torque" in capsys.readouterr().out


def test_excite_on_a_planar_arm_keeps_its_limits(tmp_path):
    """The planar arms state no limits: the defaults of ``armctl excite`` (+-pi rad, 2 rad/s,
    10 rad/s^2) hold at 1 kHz, and the design beats the random start."""
    out = tmp_path / "excitation"
    assert excite(["--model", "arm2", "--out", str(out), "--candidates", "3",
                   "--iterations", "2"]) == 0
    rows = np.loadtxt(out / "controller.csv", delimiter=",", skiprows=1)
    t, q, dq, ddq = rows[:, 0], rows[:, 1:3], rows[:, 3:5], rows[:, 5:7]
    np.testing.assert_allclose(np.diff(t), 1e-3, rtol=1e-9)
    assert np.abs(q).max() <= np.pi and np.abs(dq).max() <= 2.0 and np.abs(ddq).max() <= 10.0
    report = json.loads((out / "excitation.json").read_text())
    cond = report["condition_number"]
    assert cond["designed"] < cond["random_fourier"]
    assert report["config"]["base_parameters"] == 11
    assert (out / "excitation.toml").is_file()


@pytest.mark.parametrize("command, options", [
    ("robustness", ["--samples", "2", "--phi", "0.01", "--controller", "ismc"]),
    ("hardware", ["--profiles", "lab_2dof", "--torque-factors", "2", "--periods", "0.001",
                  "--delays", "1", "--encoder-bits", "14", "--friction-factors", "1",
                  "--controller", "computed_torque"]),
    ("tune", ["--controller", "computed_torque", "--maxiter", "1", "--popsize", "2",
              "--samples", "1"]),
])
def test_every_study_runs_on_the_identified_planar_arm(identified, tmp_path, command, options):
    """The identified folder is a model like any other: the studies besides compare take it
    unchanged (a short run each, its results written)."""
    import importlib

    from armctl.commands import COMMANDS

    out = identified[3]
    main = importlib.import_module(COMMANDS[command].module).main
    assert main(["--model", str(out), "--duration", "0.2", "--no-plots", "--quiet",
                 "--out", str(tmp_path / command), *options]) == 0
    assert any((tmp_path / command).glob("*.json"))

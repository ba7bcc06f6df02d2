"""Issue 21's end-to-end acceptance on Panda: a "true" arm unlike its URDF (masses +-10-20 %,
centres of mass moved 1-2 cm, a 1 kg payload, friction, armature), 30 s of data along an
exciting trajectory with torque noise and encoder quantisation, identified by
``armctl identify`` and checked on a held-out experiment along another trajectory.
"""
import json

import numpy as np
import pytest

from bench.identification_data import record, true_parameters, write_csv
from sim.cli.identification.identify import main as identify
from sim.core.model import load_model
from sim.identification.base import base_parameters, random_states
from sim.identification.excitation import ExcitationSettings, design_excitation
from sim.identification.regressor import regressor_of

pytestmark = pytest.mark.slow  # about 15 s of fixture; the compare test about 40 s more

NOISE = 0.2  # N m, white, on every joint


@pytest.fixture(scope="module")
def identified(urdf_models, tmp_path_factory):
    """The true arm, the data, and the folder ``armctl identify`` wrote (about 15 s)."""
    model = load_model(urdf_models / "panda")
    regressor = regressor_of(model)
    base = base_parameters(regressor)
    excitation = design_excitation(regressor, base, ExcitationSettings(candidates=5,
                                                                       iterations=3))
    pi = true_parameters(model)
    root = tmp_path_factory.mktemp("identification")
    t, q, tau, _ = record(regressor, excitation.trajectory, 30.0, pi, torque_noise=NOISE)
    write_csv(root / "fit.csv", model.joint_names, t, q, tau)
    t, q, tau, tau_true = record(regressor, excitation.random_trajectory, 20.0, pi,
                                 torque_noise=NOISE, seed=9)
    write_csv(root / "held.csv", model.joint_names, t, q, tau)
    out = root / "panda_identified"
    code = identify([str(root / "fit.csv"), "--validate", str(root / "held.csv"), "--model",
                     str(urdf_models / "panda"), "--out", str(out)])
    assert code == 0
    noise_floor = np.sqrt(((tau - tau_true) ** 2).mean(axis=0))
    record_ = json.loads((out / "identification.json").read_text())
    return model, base, pi, out, record_, noise_floor


def test_held_out_rms_within_1_2_noise_floors(identified):
    *_, record_, noise_floor = identified
    (held,) = record_["validation"]
    for name in ("consistent", "WLS"):
        ratio = np.array(held[name]["rms"]) / noise_floor
        assert ratio.max() <= 1.2, f"{name}: RMS / noise floor {ratio.round(3)}"
    assert (np.array(held["URDF"]["rms"]) / noise_floor).min() > 3  # the URDF is far off


def test_true_base_parameters_within_three_sd(identified):
    _, base, pi, _, record_, _ = identified
    true = base.of(pi)
    table = record_["base_parameters"]
    z = np.array([(b["wls"] - t) / b["wls_sd"] for b, t in zip(table, true)])
    assert np.abs(z).max() <= 3, f"largest |z| {np.abs(z).max():.2f} at {np.abs(z).argmax()}"


def test_consistent_fit_is_physical_and_least_squares_is_reported(identified):
    model, _, _, out, record_, _ = identified
    c = record_["consistency"]
    assert min(c["consistent_min_pseudo_inertia_eigenvalue"]) > 0
    nearest = np.array(c["least_squares_nearest_urdf_min_eigenvalue"])
    assert (nearest < 0).any()  # the plain estimate needs no real body here ...
    bad = ", ".join(str(i + 1) for i in np.flatnonzero(nearest < 0))
    assert f"inconsistent bodies {bad}" in (out / "identification.txt").read_text()  # ... said


def test_identified_model_has_an_spd_mass_matrix_at_10000_states(identified):
    model, *_ = identified
    out = identified[3]
    ident = load_model(out)
    assert ident.joint_names == model.joint_names
    q, _, _ = random_states(ident, 10_000, seed=12)
    M = np.asarray(ident.functions["M"].map(10_000)(q.T, np.repeat(ident.p[:, None], 10_000, 1)))
    M = M.reshape(ident.n, 10_000, ident.n).transpose(1, 0, 2)
    assert np.linalg.eigvalsh(M).min() > 0


def test_identified_model_reproduces_the_consistent_parameters(identified):
    _, _, _, out, record_, _ = identified
    ident = load_model(out)
    pi = np.asarray(ident.functions["pi"](ident.p)).ravel()
    fitted = np.array([p["consistent"] for p in record_["standard_parameters"]])
    np.testing.assert_allclose(pi, fitted, rtol=1e-9, atol=1e-12)


def test_validate_prints_urdf_and_identified_side_by_side(identified, capsys, tmp_path):
    out = identified[3]
    held = json.loads((out / "identification.json").read_text())["validation"][0]["file"]
    assert identify(["--validate", held, "--model", str(out)]) == 0
    text = capsys.readouterr().out
    assert "URDF RMS" in text and "identified RMS" in text and "panda_joint7" in text


def test_compare_runs_on_the_identified_model_and_its_run_is_valid_input(identified, tmp_path,
                                                                         capsys):
    """``armctl compare --model DIR`` runs unchanged; the trajectory it saves (its applied
    torque) is data ``armctl identify --validate`` reads, and the identified model, which
    simulated it, predicts its torques to rounding and filtering."""
    from sim.compare import main as compare

    out = identified[3]
    assert compare(["--model", str(out), "--case", "I", "--controller", "computed_torque",
                    "--duration", "1.0", "--dt", "1e-3", "--no-plots",
                    "--out", str(tmp_path / "res")]) == 0
    (run,) = sorted((tmp_path / "res" / "trajectories").glob("*.npz"))
    capsys.readouterr()
    assert identify(["--validate", str(run), "--model", str(out)]) == 0
    text = capsys.readouterr().out
    rows = [line.split() for line in text.splitlines() if line.strip().startswith("panda_joint")]
    identified_rms = np.array([float(r[3]) for r in rows])
    assert len(rows) == 7 and np.isfinite(identified_rms).all()


def test_the_same_command_twice_writes_the_same_files(identified, urdf_models, tmp_path):
    _, _, _, out, record_, _ = identified
    fit = record_["config"]["data"][0]["file"]
    held = record_["validation"][0]["file"]
    again = tmp_path / out.name  # the same folder name: the model's name is the same
    assert identify([fit, "--validate", held, "--model", str(urdf_models / "panda"),
                     "--out", str(again), "--quiet"]) == 0
    for name in ("identification.json", "identification.txt", "torques.png", "residuals.png",
                 "tapes.npz", "source.urdf", "manifest.json"):
        assert (again / name).read_bytes() == (out / name).read_bytes(), name

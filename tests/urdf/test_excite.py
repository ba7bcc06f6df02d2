"""``armctl excite`` on UR5: every limit held at 1 kHz over a period, the condition number
below a random Fourier trajectory's of the same limits, and the files a scenario and a
robot's controller read."""
import csv
import json
import tomllib

import numpy as np
import pytest

from sim.cli.identification.excite import main as excite
from sim.core.model import load_model

pytestmark = pytest.mark.slow  # the design takes about 10 s


@pytest.fixture(scope="module")
def excited(urdf_models, tmp_path_factory):
    out = tmp_path_factory.mktemp("excite") / "ur5"
    assert excite(["--model", str(urdf_models / "ur5"), "--out", str(out), "--candidates", "5",
                   "--iterations", "2", "--periods", "2"]) == 0
    return load_model(urdf_models / "ur5"), out


def _table(path):
    with open(path, newline="") as handle:
        header = next(csv.reader(handle))
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def test_every_limit_holds_at_1_khz(excited):
    model, out = excited
    header, rows = _table(out / "controller.csv")
    n = model.n
    t, q, dq, ddq = rows[:, 0], rows[:, 1:1 + n], rows[:, 1 + n:1 + 2 * n], rows[:, 1 + 2 * n:]
    np.testing.assert_allclose(np.diff(t), 1e-3, rtol=1e-9)
    lim = model.limits
    assert (q >= lim.lower).all() and (q <= lim.upper).all()
    assert (np.abs(dq) <= lim.velocity).all()
    assert (np.abs(ddq) <= 10.0).all()  # --acceleration's default
    np.testing.assert_allclose(dq[0], 0, atol=1e-12)  # starts at rest
    np.testing.assert_allclose(ddq[0], 0, atol=1e-12)
    # the CSV's rates are the derivative of its positions
    np.testing.assert_allclose(np.gradient(q, t, axis=0)[1:-1], dq[1:-1], atol=1e-4)
    assert header == ["t"] + [f"{k}_{j}" for k in ("q", "dq", "ddq") for j in model.joint_names]
    report = json.loads((out / "excitation.json").read_text())
    assert max(max(v) for v in report["limit_fraction_reached"].values()) <= 1.0


def test_condition_number_below_a_random_trajectory(excited):
    _, out = excited
    cond = json.loads((out / "excitation.json").read_text())["condition_number"]
    assert cond["designed"] < cond["random_fourier"]


def test_scenario_file_names_every_joint_and_its_recording(excited):
    model, out = excited
    scenario = tomllib.loads((out / "excitation.toml").read_text())
    assert scenario["duration"] == 20.0
    (case,) = scenario["case"]
    assert list(case["joints"]) == model.joint_names
    assert all(j["kind"] == "recorded" and j["file"] == "excitation.csv"
               for j in case["joints"].values())
    header, rows = _table(out / "excitation.csv")
    assert header == ["t"] + [f"q_{j}" for j in model.joint_names]
    assert rows[-1, 0] == pytest.approx(20.0)

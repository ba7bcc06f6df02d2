"""``armctl identify`` and ``armctl excite`` refuse bad input with exit 2 and one line that
names the file (or flag) and the reason, before any fit."""
import numpy as np
import pytest

from bench.identification_data import write_csv
from sim.cli.identification.excite import main as excite
from sim.cli.identification.identify import main as identify

RATE = 1000.0


def _data(n: int, seconds: float = 3.0, seed: int = 0):
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * RATE)) / RATE
    q = np.sin(np.outer(t, np.arange(1, n + 1)) * 0.7) + rng.normal(0, 1e-4, (t.size, n))
    return t, q, rng.normal(0, 1, (t.size, n))


@pytest.fixture(scope="module")
def ur5(urdf_models):
    return urdf_models / "ur5"


def _run(capsys, *argv) -> tuple[int, str]:
    try:
        code = identify(list(argv))
    except SystemExit as stop:  # argparse's errors
        code = stop.code
    err = capsys.readouterr().err.strip()
    return code, err


JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
          "wrist_2_joint", "wrist_3_joint"]


def _csv(path, header, rows):
    np.savetxt(path, rows, delimiter=",", header=",".join(header), comments="")
    return str(path)




@pytest.mark.parametrize("edit, reason", [
    (lambda h, r: (h[:-1], r[:, :-1]), "missing column 'tau_wrist_3_joint'"),
    (lambda h, r: (h + ["temperature"], np.column_stack([r, r[:, 0]])),
     "unknown column 'temperature'"),
    (lambda h, r: ([c.replace("elbow_joint", "knee") for c in h], r), "unknown column 'q_knee'"),
    (lambda h, r: (h, np.vstack([r[:10], r[9:]])), "duplicate time"),
    (lambda h, r: (h, r[np.r_[0:5, 6, 5, 7:len(r)]]), "times not increasing"),
    (lambda h, r: (h, np.where(np.arange(len(r))[:, None] == 7, np.nan, r)), "not finite"),
    (lambda h, r: (h, r[:50]), "samples; the 10 Hz filter needs at least"),
    (lambda h, r: (h, np.delete(r, 100, axis=0)), "non-uniform sampling"),
])
def test_bad_csv_exits_2_naming_file_and_reason(ur5, tmp_path, capsys, edit, reason):
    t, q, tau = _data(6)
    header = ["t"] + [f"q_{j}" for j in JOINTS] + [f"tau_{j}" for j in JOINTS]
    header, rows = edit(header, np.column_stack([t, q, tau]))
    path = _csv(tmp_path / "bad.csv", header, rows)
    code, err = _run(capsys, path, "--model", str(ur5), "--out", str(tmp_path / "out"))
    assert code == 2 and path in err and reason in err, err
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_npz_with_other_joints_exits_2(ur5, tmp_path, capsys):
    t, q, tau = _data(7)
    np.savez(tmp_path / "seven.npz", t=t, q=q, tau=tau)
    code, err = _run(capsys, str(tmp_path / "seven.npz"), "--model", str(ur5), "--out",
                     str(tmp_path / "out"))
    assert code == 2 and "seven.npz" in err and "has 7 joints; the model has 6" in err, err


def test_rank_deficient_experiment_names_what_it_cannot_see(ur5, tmp_path, capsys):
    """The wrist's last joint never moves (its encoder reads a constant)."""
    t, q, tau = _data(6, seconds=8.0)
    q[:, 5] = 0.3
    write_csv(tmp_path / "still.csv", JOINTS, t, q, tau)
    code, err = _run(capsys, str(tmp_path / "still.csv"), "--model", str(ur5), "--out",
                     str(tmp_path / "out"))
    assert code == 2 and "still.csv" in err and "rank-deficient" in err, err
    assert "b_6" in err and "fc_6" in err


def test_too_few_samples_for_the_base_parameters_exits_2(ur5, tmp_path, capsys):
    """1 s at 1 kHz passes the filter's minimum (601 samples) but leaves 12 decimated
    samples per joint, fewer than UR5's base parameters."""
    t, q, tau = _data(6, seconds=1.0)
    write_csv(tmp_path / "short.csv", JOINTS, t, q, tau)
    code, err = _run(capsys, str(tmp_path / "short.csv"), "--model", str(ur5), "--out",
                     str(tmp_path / "out"))
    assert code == 2 and "short.csv" in err and "are needed: record longer" in err, err
    assert len(err.splitlines()) == 1 and not (tmp_path / "out").exists()


def test_a_model_without_a_regressor_exits_2(tmp_path, capsys):
    """A folder from before the regressor (here arm2's manifest without it) is refused."""
    import json
    import shutil

    from sim.core.model import model_folder

    old = tmp_path / "old_arm2"
    shutil.copytree(model_folder("arm2"), old)
    manifest = json.loads((old / "manifest.json").read_text())
    del manifest["regressor"]
    (old / "manifest.json").write_text(json.dumps(manifest))
    code, err = _run(capsys, "x.csv", "--model", str(old), "--out", str(tmp_path / "o"))
    assert code == 2 and "--model" in err and "no regressor" in err, err


def test_out_holding_other_files_is_refused_before_reading(ur5, tmp_path, capsys):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    code, err = _run(capsys, "missing.csv", "--model", str(ur5), "--out", str(tmp_path / "out"))
    assert code == 2 and "--out" in err and (tmp_path / "out" / "notes.txt").exists()


@pytest.mark.parametrize("argv, flag", [
    (["--harmonics", "0"], "--harmonics"), (["--frequency", "-1"], "--frequency"),
    (["--margin", "1"], "--margin"), (["--acceleration", "nan"], "--acceleration"),
])
def test_excite_bad_flags_exit_2(ur5, tmp_path, capsys, argv, flag):
    with pytest.raises(SystemExit) as stop:
        excite(["--model", str(ur5), "--out", str(tmp_path / "o"), *argv])
    assert stop.value.code == 2 and flag in capsys.readouterr().err


def test_an_armctl_trajectory_takes_the_held_torque_at_the_half_step(tmp_path):
    """u[j] is held over [t_j, t_j+1): the effort at sample j is (u[j-1] + u[j]) / 2."""
    from sim.identification.data import read_experiment

    t = np.arange(6) * 0.01
    u = np.arange(12.0).reshape(6, 2) ** 2
    np.savez(tmp_path / "run.npz", t=t, q=np.zeros((6, 2)), dq=np.zeros((6, 2)), u=u,
             controller=np.str_("ismc"))
    run = read_experiment(tmp_path / "run.npz", ["a", "b"])
    assert run.kind == "trajectory"
    np.testing.assert_array_equal(run.t, t[1:])
    np.testing.assert_array_equal(run.tau, (u[:-1] + u[1:]) / 2)

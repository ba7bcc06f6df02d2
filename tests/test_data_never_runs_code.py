"""Issue 25, row 1: a trajectory, a results file or a model folder never loads native code.

Each attack uses a harmless shared library whose constructor writes a marker file; the
marker must never appear. The library is built with the machine's C compiler.
"""
import json
import shutil
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from armctl.base.tape import TapeError, function_from_tape, tape_of
from sim.core.manifest import ManifestError
from sim.core.model import load_model
from sim.core.saved_runs import read_trajectory

_CONSTRUCTOR = r"""
#include <stdio.h>
#include <stdlib.h>
__attribute__((constructor)) static void mark(void) {
    const char *path = getenv("ARMCTL_TEST_MARKER");
    FILE *f = fopen(path ? path : "/tmp/armctl-evil-marker", "w");
    if (f) { fputs("ran\n", f); fclose(f); }
}
int f(const double **arg, double **res, long long *iw, double *w, int mem) { return 0; }
"""


@pytest.fixture
def evil(tmp_path, monkeypatch):
    """(path of the library, path of the marker it would write)."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    source, lib, marker = tmp_path / "evil.c", tmp_path / "evil.so", tmp_path / "marker"
    source.write_text(_CONSTRUCTOR)
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(lib), str(source)], check=True)
    monkeypatch.setenv("ARMCTL_TEST_MARKER", str(marker))
    return lib, marker


def _serialised_external(lib) -> str:
    """What an attacker stores: CasADi's serialisation of an ``external`` naming ``lib``,
    made in a child process (making it loads the library, in the attacker's process)."""
    code = f"import casadi as ca; print(ca.external('f', {str(lib)!r}).serialize())"
    env = {"ARMCTL_TEST_MARKER": "/dev/null", "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                          text=True, env=env).stdout.strip()


def _trajectory(path, **points):
    t = np.linspace(0, 1, 11)
    q = np.zeros((11, 2))
    np.savez(path, t=t, q=q, dq=q, q_ref=q, u=q[:-1], p=np.array([1.0, 2, 0.5, 0.5, 0, 9.81]),
             parameter_names=np.array(["m1", "m2", "l1", "l2", "mp", "g"]),
             case=np.str_("I"), controller=np.str_("ismc"), variant=np.str_("paper"),
             model=np.str_("arm2"), **points)


def test_a_serialised_external_in_a_trajectory_never_runs(tmp_path, evil):
    lib, marker = evil
    blob = np.frombuffer(_serialised_external(lib).encode("ascii"), dtype=np.uint8)
    path = tmp_path / "evil.npz"
    _trajectory(path, points=blob)
    with pytest.raises(ValueError, match="missing"):
        read_trajectory(path)
    from sim.animate import main
    with pytest.raises(SystemExit) as exit_:
        main([str(path), "--out", str(tmp_path / "x.gif"), "--quiet"])
    assert exit_.value.code == 2
    # the blob where the tape should be: refused as data, never deserialised
    _trajectory(path, **{f"points.{k}": v for k, v in tape_of(load_model("arm2").functions[
        "points"]).items()} | {"points.ops": blob})
    with pytest.raises(ValueError, match="points.*ops"):
        read_trajectory(path)
    assert not marker.exists()


@pytest.mark.parametrize("name", ["../evil.npz", "trajectories/../../evil.npz", "/abs/evil.npz"])
def test_a_results_file_cannot_name_a_trajectory_outside_its_folder(tmp_path, evil, capsys, name):
    lib, marker = evil
    evil_file = tmp_path / "evil.npz"
    _trajectory(evil_file, points=np.frombuffer(_serialised_external(lib).encode("ascii"),
                                                dtype=np.uint8))
    out = tmp_path / "res"
    from sim.compare import main as compare
    assert compare(["--case", "I", "--duration", "0.01", "--no-plots", "--quiet",
                    "--out", str(out)]) == 0
    results = json.loads((out / "results.json").read_text())
    results["runs"][0]["trajectory"] = name.replace("/abs/evil.npz", str(evil_file))
    (out / "results.json").write_text(json.dumps(results))
    capsys.readouterr()
    from sim.report import main
    assert main([str(out), "--quiet"]) == 2
    assert "is not a file under trajectories/ of its folder" in capsys.readouterr().err
    assert not marker.exists()


def test_a_tape_holds_only_arithmetic(evil):
    lib, marker = evil
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.sin(x[0]) * x[1] + 2])
    tape = tape_of(f)
    g = function_from_tape("f", tape, ["x"], ["o"])
    assert float(g([0.3, 2.0])) == float(f([0.3, 2.0]))
    bad = dict(tape, ops=tape["ops"].copy())
    bad["ops"][-2, 0] = ca.OP_CALL
    with pytest.raises(TapeError, match="not an elementary operation"):
        function_from_tape("f", bad, ["x"], ["o"])
    bad = dict(tape, ops=tape["ops"].copy())
    bad["ops"][0, 2] = 99  # an input that does not exist
    with pytest.raises(TapeError, match="does not exist"):
        function_from_tape("f", bad, ["x"], ["o"])
    with pytest.raises(TapeError, match="integers"):
        function_from_tape("f", dict(tape, ops=tape["ops"].astype(object)), ["x"], ["o"])
    assert not marker.exists()


def test_a_model_folder_never_loads_its_casadi_files(tmp_path, evil):
    """The model's ``.casadi`` files are for CasADi users; armctl builds its functions from
    ``tapes.npz``. An ``external`` put in a ``.casadi`` file (with the manifest's hash
    updated, as an attacker would) is never loaded."""
    lib, marker = evil
    folder = tmp_path / "arm2"
    shutil.copytree(_committed("arm2"), folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    (folder / "G.casadi").write_text(_serialised_external(lib))
    import hashlib
    manifest["files"]["G.casadi"] = hashlib.sha256((folder / "G.casadi").read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(manifest))
    model = load_model(str(folder))
    assert model.G([0.0, 0.0]).round(4).tolist() == [17.1675, 4.905]
    assert not marker.exists()


def test_a_model_folder_with_a_call_in_its_tape_is_refused(tmp_path):
    folder = tmp_path / "arm2"
    shutil.copytree(_committed("arm2"), folder)
    with np.load(folder / "tapes.npz") as data:
        arrays = {k: data[k] for k in data.files}
    arrays["G.ops"][3, 0] = ca.OP_CALL
    from armctl.base.npz import write_npz
    with open(folder / "tapes.npz", "wb") as handle:
        write_npz(handle, arrays)
    manifest = json.loads((folder / "manifest.json").read_text())
    import hashlib
    manifest["files"]["tapes.npz"] = hashlib.sha256((folder / "tapes.npz").read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ManifestError, match=r"\(G\).*not an elementary operation"):
        load_model(str(folder))


def _committed(name):
    from sim.core.model import GENERATED_DIR
    return GENERATED_DIR / name

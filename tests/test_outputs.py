"""Written files follow the umask, nothing is left half-written, caches live in the user's
cache directory and the committed models are found in a checkout and in a wheel."""
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from sim.core.model import GENERATED_DIR
from sim.core.outputs import atomic_path, atomic_write, file_mode, write_json
from sim.engine.backends import cache

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def umask():
    """Set the process umask for one test (restored afterwards)."""
    old = os.umask(0o022)
    yield lambda mask: os.umask(mask)
    os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("mask, expected", [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600),
                                            (0o027, 0o640)])
def test_atomic_writes_follow_the_umask(umask, tmp_path, mask, expected):
    umask(mask)
    assert file_mode() == expected
    write_json(tmp_path / "a" / "results.json", {"x": 1})
    atomic_write(tmp_path / "arrays.npz", lambda h: np.savez(h, t=np.arange(3)))
    with atomic_path(tmp_path / "movie.gif") as tmp:
        assert tmp.suffix == ".gif" and tmp.parent == tmp_path
        tmp.write_bytes(b"GIF89a")
    for name in ("a/results.json", "arrays.npz", "movie.gif"):
        assert _mode(tmp_path / name) == expected, name
    assert _mode(tmp_path / "a") == 0o777 & ~mask


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "results.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_derived_model_files_follow_the_umask(umask, tmp_path):
    from derive.codegen.planar import write_model

    umask(0o022)
    write_model(2, tmp_path / "models" / "arm2")
    folder = tmp_path / "models" / "arm2"
    assert _mode(folder) == 0o755 and _mode(tmp_path / "models") == 0o755
    assert {_mode(p) for p in folder.iterdir()} == {0o644}


def test_cache_entries_are_readable_by_all_under_022(umask, tmp_path, arm2):
    from sim.engine import SimulationSettings, Simulator
    from sim.studies.common.runs import design_controller

    umask(0o022)
    Simulator(arm2, design_controller("ismc", arm2), SimulationSettings(dt=1e-3, duration=0.01),
              cache=tmp_path / "engine")
    entries = sorted((tmp_path / "engine").iterdir())
    assert {p.suffix for p in entries} == {".so", ".json"}
    assert {_mode(p) for p in entries if p.suffix == ".json"} == {0o644}
    assert {_mode(p) for p in entries if p.suffix == ".so"} == {0o755}


def test_cache_dir_is_the_users(monkeypatch, tmp_path):
    monkeypatch.delenv("ARMCTL_CACHE", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_dir() == tmp_path / "home" / ".cache" / "armctl"
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir() == tmp_path / "xdg" / "armctl"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")  # invalid by the XDG specification
    assert cache.cache_dir() == tmp_path / "home" / ".cache" / "armctl"
    monkeypatch.setenv("ARMCTL_CACHE", str(tmp_path / "mine"))
    assert cache.cache_dir() == tmp_path / "mine"


def test_models_are_the_checkouts_generated_folder():
    assert GENERATED_DIR == REPO / "generated"


def test_derive_writes_into_the_checkout_or_needs_out(monkeypatch, tmp_path, capsys):
    import derive.__main__ as cli

    assert cli.checkout_models() == REPO / "generated"
    monkeypatch.setattr(cli, "REPO", tmp_path / "site-packages")  # as installed: no checkout
    assert cli.checkout_models() is None
    with pytest.raises(SystemExit) as exc:
        cli.main(["--links", "2"])
    assert exc.value.code == 2
    assert "argument --out: required outside a source checkout" in capsys.readouterr().err
    assert not (tmp_path / "site-packages").exists()


def test_remembered_results_are_computed_once_and_survive_corruption(monkeypatch, tmp_path):
    from sim.core.user_cache import remembered

    monkeypatch.setenv("ARMCTL_CACHE", str(tmp_path))
    calls = []

    def compute():
        calls.append(1)
        return np.arange(6.0).reshape(2, 3)

    key = [np.eye(2), "v1"]
    first = remembered("demo", key, compute)
    np.testing.assert_array_equal(remembered("demo", key, compute), first)
    assert len(calls) == 1
    (entry,) = (tmp_path / "demo").glob("*.npy")
    entry.write_bytes(b"garbage")
    np.testing.assert_array_equal(remembered("demo", key, compute), first)
    assert len(calls) == 2
    remembered("demo", [np.eye(2) * 2, "v1"], compute)  # another key: computed
    assert len(calls) == 3


def test_a_remembered_gain_needs_no_python_control(tmp_path):
    import subprocess
    import sys

    probe = ("import sys, numpy as np\nfrom sim.controllers.design import lqr_gain\n"
             "K = lqr_gain(np.array([[0., 1.], [0., 0.]]), np.array([[0.], [1.]]), np.eye(2), np.eye(1))\n"
             "print('control' in sys.modules, K.round(6).tolist())\n")
    env = {**__import__("os").environ, "ARMCTL_CACHE": str(tmp_path)}
    first = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                           check=True).stdout.split(" ", 1)
    second = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                            check=True).stdout.split(" ", 1)
    assert first[0] == "True" and second[0] == "False"
    assert first[1] == second[1] == "[[1.0, 1.732051]]\n"

"""Issue #25 row 18: a full disk gives one line naming the path and the free space, and leaves
nothing half-written; a cache whose write (not its probe) fails falls back like an unusable one."""
import errno
import os
import subprocess
import sys
import warnings

import pytest

from armctl.base.command import Parser
from armctl.base.disk import DiskFull
from armctl.base.output_folder import OutputFolder


def _full(*args):
    raise OSError(errno.ENOSPC, "No space left on device", *args)


def test_a_full_disk_in_a_study_is_one_line_and_the_earlier_results_stay(tmp_path, capsys):
    out = tmp_path / "R"
    with OutputFolder(Parser(prog="t"), "--out", out, "t") as inside:
        (inside / "results.json").write_text("earlier")
    with pytest.raises(DiskFull) as exc:
        with OutputFolder(Parser(prog="t"), "--out", out, "t") as inside:
            _full(str(inside / "trajectories" / "I_ismc.npz"))
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 1 and len(err) == 1, err
    assert f"no space left on the disk of {out} (writing {out}/trajectories/I_ismc.npz; " in err[0]
    assert " free)" in err[0] and "is as it was" in err[0]
    assert (out / "results.json").read_text() == "earlier"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["R"]


def test_compare_on_a_full_disk_is_one_line(tmp_path, capsys, monkeypatch):
    from sim.compare import main

    monkeypatch.setattr("armctl.base.output_folder.write_marker", lambda folder, tool: _full())
    with pytest.raises(DiskFull):
        main(["--duration", "0.05", "--dt", "1e-3", "--no-plots", "--case", "I", "--controller",
              "lqrt", "--quiet", "--out", str(tmp_path / "R")])
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no space left on the disk of" in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_derive_on_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    from derive.__main__ import main

    monkeypatch.setattr("derive.codegen.artifacts.write_npz", lambda handle, arrays: _full())
    assert main(["--links", "2", "--out", str(tmp_path / "arm2"), "--quiet"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"no space left on the disk of {tmp_path / 'arm2'}" in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_standard_output_on_dev_full_is_one_line(tmp_path):
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "derive", "--links", "2", "--quiet",
                               "--out", str(tmp_path / "arm2")], stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=300,
                              env={**os.environ, "PYTHONPATH": os.getcwd()})
    err = done.stderr.strip().splitlines()
    assert done.returncode == 1 and len(err) == 1, done.stderr
    assert "no space left on standard output" in err[0]


def test_a_cache_whose_write_fails_falls_back(tmp_path, monkeypatch):
    from sim.engine.backends import cache

    real, calls = cache._build, []

    def build(name, write_source, compiler, flags, libs, lib, meta, key):
        calls.append(lib.parent)
        if len(calls) == 1:
            _full(str(lib))
        return real(name, write_source, compiler, flags, libs, lib, meta, key)

    monkeypatch.setattr(cache, "_build", build)
    monkeypatch.setattr(cache, "_FALLBACK", {})

    def source(path):
        path.write_text("double armctl_probe(double x) { return 2 * x; }\n")

    if cache.find_compiler() is None:
        pytest.skip("no C compiler")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        library, origin = cache.load_or_build("probe", ["disk-full-test"], source,
                                              tmp_path / "cache", symbol="armctl_probe")
    assert origin == "compiled" and calls[0] == tmp_path / "cache" and calls[1] != calls[0]
    notices = [str(w.message) for w in seen if "engine cache" in str(w.message)]
    assert len(notices) == 1 and "No space left on device" in notices[0], notices

"""--out folders: checked before any work, filled aside, swapped in whole, leftovers cleaned."""
import os
import subprocess
import sys

import pytest

from armctl.base.command import Parser
from armctl.base.output_folder import MARKER, OutputFolder
from sim.compare import main as compare

SHORT = ["--duration", "0.05", "--dt", "1e-3", "--no-plots", "--case", "I", "--controller", "lqrt"]


def _refused(path, capsys, projected=0):
    with pytest.raises(SystemExit) as exc:
        OutputFolder(Parser(prog="tool"), "--out", path, "tool", projected)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and len(err.strip().splitlines()) == 1 and "--out" in err
    return err


def test_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "out").write_text("x")
    assert "is a file" in _refused(tmp_path / "out", capsys)


def test_a_folder_with_the_users_files_is_refused_and_kept(tmp_path, capsys):
    folder = tmp_path / "v"
    (folder / "sub").mkdir(parents=True)
    (folder / "notes.txt").write_text("mine")
    assert "armctl did not write" in _refused(folder, capsys)
    assert (folder / "notes.txt").read_text() == "mine" and (folder / "sub").is_dir()


def test_an_unwritable_parent_is_refused(tmp_path, capsys):
    assert "not a writable folder" in _refused("/proc/armctl-out", capsys)  # even for root
    if os.geteuid() != 0:
        parent = tmp_path / "ro"
        parent.mkdir(mode=0o555)
        assert "not a writable folder" in _refused(parent / "out", capsys)


def test_no_room_for_the_projected_outputs_is_refused(tmp_path, capsys, monkeypatch):
    import shutil

    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda p: usage._replace(free=10_000_000))
    assert "need about 1.0 GB" in _refused(tmp_path / "out", capsys, projected=10**9)


def test_results_are_swapped_in_whole_and_replace_earlier_ones(tmp_path):
    out = tmp_path / "out"
    folder = OutputFolder(Parser(prog="t"), "--out", out, "t")
    with folder as inside:
        (inside / "a.json").write_text("1")
        assert not out.exists()
    assert (out / "a.json").read_text() == "1" and (out / MARKER).is_file()
    with OutputFolder(Parser(prog="t"), "--out", out, "t") as inside:
        (inside / "b.json").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "b.json"])
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_failed_run_leaves_the_earlier_results(tmp_path):
    out = tmp_path / "out"
    with OutputFolder(Parser(prog="t"), "--out", out, "t") as inside:
        (inside / "a.json").write_text("1")
    with pytest.raises(RuntimeError):
        with OutputFolder(Parser(prog="t"), "--out", out, "t") as inside:
            (inside / "a.json").write_text("half")
            raise RuntimeError("interrupted")
    assert (out / "a.json").read_text() == "1"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_leftovers_of_a_killed_run_are_cleaned(tmp_path):
    from armctl.base.leftovers import lock_folder, release

    out = tmp_path / "out"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    stale = tmp_path / f".out.tmp-{dead}-0000"
    stale.mkdir()
    (stale / "trajectory.raw").write_text("partial")
    live = tmp_path / f".out.tmp-{os.getpid()}-1111"  # a run in progress (its lock held)
    live.mkdir()
    lock = lock_folder(live)
    try:
        OutputFolder(Parser(prog="t"), "--out", out, "t")
    finally:
        release(lock)
    assert not stale.exists() and live.exists()


def test_compare_checks_out_before_simulating(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    with pytest.raises(SystemExit) as exc:
        compare([*SHORT, "--out", str(tmp_path / "file")])
    assert exc.value.code == 2 and "--out" in capsys.readouterr().err


def test_compare_prints_the_projected_size_and_leaves_no_temporary_files(tmp_path, capsys):
    assert compare([*SHORT, "--out", str(tmp_path / "res")]) == 0
    assert "armctl: writing about" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]
    assert (tmp_path / "res" / "results.json").is_file()

"""Issue #25 rows 2-8: an output folder is ours only if its marker proves it; the swap checks
again; --out . and --out inside a model are refused; leftovers are judged by their lock, not
their process id; loading a model that a derive swaps gives the model, not a traceback."""
import json
import os
import shutil
import subprocess
import sys
import threading
import time

import pytest

from armctl.base.command import Parser
from armctl.base.output_folder import OutputFolder, SwapRefused
from armctl.base.ownership import MARKER, foreign_entry, write_marker


def _refused(path, capsys):
    with pytest.raises(SystemExit) as exc:
        OutputFolder(Parser(prog="tool"), "--out", path, "tool")
    err = capsys.readouterr().err
    assert exc.value.code == 2 and len(err.strip().splitlines()) == 1, err
    return err


def _results(out, text="1"):
    with OutputFolder(Parser(prog="t"), "--out", out, "t") as inside:
        (inside / "results.json").write_text(text)
        (inside / "sub").mkdir()
        (inside / "sub" / "a.npz").write_bytes(b"x")


# --- row 2: a file added while the study runs is never deleted at the swap

def test_a_file_added_during_the_run_is_kept_and_the_results_set_aside(tmp_path, capsys):
    out = tmp_path / "R"
    _results(out)
    with pytest.raises(SwapRefused) as exc:
        with OutputFolder(Parser(prog="t"), "--out", out, "t") as inside:
            (inside / "results.json").write_text("2")
            (out / "notes.txt").write_text("mine")  # the user, meanwhile
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 1 and len(err) == 1 and "notes.txt" in err[0], err
    assert (out / "notes.txt").read_text() == "mine" and (out / "results.json").read_text() == "1"
    (aside,) = [p for p in tmp_path.iterdir() if p.name.startswith("R.")]
    assert (aside / "results.json").read_text() == "2" and str(aside) in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["R", aside.name])


def test_a_file_changed_during_the_run_is_kept(tmp_path, capsys):
    out = tmp_path / "R"
    _results(out)
    with pytest.raises(SwapRefused):
        with OutputFolder(Parser(prog="t"), "--out", out, "t"):
            (out / "results.json").write_text("edited by hand")
    assert (out / "results.json").read_text() == "edited by hand"
    assert "has changed since armctl wrote it" in capsys.readouterr().err


# --- row 4: a marker must prove it is ours

@pytest.mark.parametrize("marker", ["sim.compare\n", "sim.compare\nthesis.tex\n",
                                    "armctl-output/2 t\nsha256 0\n0  1  thesis.tex\n"])
def test_a_marker_that_proves_nothing_vouches_for_nothing(tmp_path, capsys, marker):
    out = tmp_path / "R"
    out.mkdir()
    (out / MARKER).write_text(marker)
    (out / "thesis.tex").write_text("mine")
    assert "does not prove" in _refused(out, capsys) or "thesis.tex" in _refused(out, capsys)
    assert (out / "thesis.tex").read_text() == "mine"


def test_a_signed_marker_proves_the_folder_and_a_changed_file_is_foreign(tmp_path):
    out = tmp_path / "R"
    _results(out)
    assert foreign_entry(out) is None
    (out / "sub" / "a.npz").write_bytes(b"y")
    assert foreign_entry(out) == "sub/a.npz, which has changed since armctl wrote it"
    write_marker(out, "t")
    (out / "sub" / "b.txt").write_text("mine")
    assert foreign_entry(out) == "sub/b.txt, which armctl did not write"


# --- row 5 and 6: --out . and --out inside the --model folder, refused up front

def test_out_dot_and_a_folder_holding_the_current_one_are_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert "is the current folder" in _refused(".", capsys)
    (tmp_path / "a").mkdir()
    monkeypatch.chdir(tmp_path / "a")
    assert "holding the current one" in _refused("..", capsys)


def test_out_inside_a_model_folder_is_refused(tmp_path, capsys):
    from sim.core.model import GENERATED_DIR

    model = tmp_path / "arm2"
    shutil.copytree(GENERATED_DIR / "arm2", model)
    assert "inside the generated model folder" in _refused(model / "res", capsys)
    assert not (model / "res").exists()


def test_compare_refuses_out_inside_its_model_before_any_work(tmp_path, capsys):
    from sim.compare import main
    from sim.core.model import GENERATED_DIR

    model = tmp_path / "arm2"
    shutil.copytree(GENERATED_DIR / "arm2", model)
    with pytest.raises(SystemExit) as exc:
        main(["--model", str(model), "--duration", "0.01", "--out", str(model / "res")])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1 and "--out" in err[0]
    assert not (model / "res").exists()


# --- row 7: a run in another PID namespace (its PID looks dead here) keeps its folder

def test_a_locked_leftover_is_left_alone_whatever_its_process_id(tmp_path):
    out = tmp_path / "out"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    live = tmp_path / f".out.tmp-{dead}-0000"  # as another namespace's run names it
    live.mkdir()
    (live / "trajectory.raw").write_text("being written")
    holder = subprocess.Popen(
        [sys.executable, "-c", "import fcntl, os, sys; fd = os.open(sys.argv[1], os.O_RDONLY); "
         "fcntl.flock(fd, fcntl.LOCK_EX); print('locked', flush=True); sys.stdin.read()",
         str(live)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        OutputFolder(Parser(prog="t"), "--out", out, "t")
        assert (live / "trajectory.raw").read_text() == "being written"
    finally:
        holder.stdin.close()
        holder.wait()
    OutputFolder(Parser(prog="t"), "--out", out, "t")  # its holder has ended: now stale
    assert not live.exists()


def test_the_temporary_folder_is_locked_while_the_run_writes(tmp_path):
    from armctl.base.leftovers import lock_folder

    with OutputFolder(Parser(prog="t"), "--out", tmp_path / "out", "t") as inside:
        probe = subprocess.run(
            [sys.executable, "-c", "import fcntl, os, sys; fd = os.open(sys.argv[1], os.O_RDONLY)\n"
             "try: fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\n"
             "except BlockingIOError: print('held')", str(inside)],
            capture_output=True, text=True)
        assert probe.stdout.strip() == "held"
    fd = lock_folder(tmp_path / "out")
    assert fd is not None
    os.close(fd)


# --- row 3: derive --out with a foreign manifest.json

def test_derive_refuses_a_folder_whose_manifest_is_not_a_models(tmp_path):
    from derive.codegen.artifacts import OutputFolderError, check_output_folder

    out = tmp_path / "D"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "manifest.json").write_text(json.dumps({"files": ["notes.txt"]}))
    with pytest.raises(OutputFolderError, match="no manifest.json of a generated model"):
        check_output_folder(out)
    (out / "manifest.json").write_text(json.dumps(
        {"model": "x", "functions": {}, "source_sha256": "0", "tapes": "t",
         "files": {"notes.txt": "0" * 64}}))
    with pytest.raises(OutputFolderError, match="notes.txt, which has changed"):
        check_output_folder(out)
    assert (out / "notes.txt").read_text() == "mine"


def test_derive_refuses_out_dot_and_out_inside_a_model(tmp_path, monkeypatch):
    from derive.codegen.artifacts import OutputFolderError, check_output_folder
    from sim.core.model import GENERATED_DIR

    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutputFolderError, match="current folder"):
        check_output_folder(".")
    shutil.copytree(GENERATED_DIR / "arm2", tmp_path / "arm2")
    with pytest.raises(OutputFolderError, match="inside the generated model folder"):
        check_output_folder(tmp_path / "arm2" / "sub")
    check_output_folder(tmp_path / "arm2")  # a model folder itself may be replaced


# --- row 8: load_model while a derive swaps the folder

def test_loading_a_model_that_is_being_swapped_gives_the_model(tmp_path):
    from derive.codegen.artifacts import _swap_in
    from sim.core.model import GENERATED_DIR, load_model

    out = tmp_path / "arm2"
    shutil.copytree(GENERATED_DIR / "arm2", out)
    stop = threading.Event()
    started = time.perf_counter()
    load_model(out)
    # derives one after another (each takes seconds in truth): a swap every few loads, so
    # that swaps land inside loads whatever the machine's load (a fixed 10 ms gap let a
    # machine busy with other work swap more often than one load took, 50 times in a row)
    gap = max(0.01, 3 * (time.perf_counter() - started))

    def swapper():
        k = 0
        while not stop.is_set():
            fresh = tmp_path / f".arm2.tmp-{k}"
            shutil.copytree(GENERATED_DIR / "arm2", fresh)
            _swap_in(fresh, out)
            k += 1
            stop.wait(gap)

    thread = threading.Thread(target=swapper)
    thread.start()
    try:
        for _ in range(25):
            assert load_model(out).n == 2
    finally:
        stop.set()
        thread.join()

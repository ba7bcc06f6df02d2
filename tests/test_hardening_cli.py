"""Issue 13, the rows about the command lines: validation before any work, output folders
that are never mixed, destroyed or left behind (signals, SIGKILL), and plots of studies
where everything diverged.

Each test names the row of the issue's table it keeps fixed.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.read_only import read_only

SHORT = ["--duration", "0.05", "--dt", "1e-3", "--no-plots", "--quiet"]


def _exits_2(main, argv, capsys) -> str:
    """The one line ``main(argv)`` exits (or returns) 2 with."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "Traceback" not in err[0], err
    return err[0]


def _main(tool: str):
    import importlib

    return importlib.import_module({"derive": "derive.__main__"}.get(tool, f"sim.cli.{tool}")).main


# --- rows: --seed -1, --seed 4294967296, --scheduler bogus, --duration 1e308, --dt nan, ...

@pytest.mark.parametrize("tool, argv, needle", [
    ("robustness", ["--seed", "-1"], "argument --seed: --seed must be a whole number from 0 to 4294967295, got '-1'"),
    ("tune", ["--seed", "4294967296"], "argument --seed: --seed must be a whole number from 0 to 4294967295"),
    ("robustness", ["--seed", "4294967295", "--samples", "0"], "argument --samples: 0 must be >= 1"),
    ("robustness", ["--scheduler", "bogus"], "argument --scheduler: 'bogus': missing port number"),
    ("robustness", ["--scheduler", "tcp://127.0.0.1:0"], "a port from 1 to 65535"),
    ("robustness", ["--scheduler", "tcp://127.0.0.1:99999"], "a port from 1 to 65535"),
    ("robustness", ["--scheduler", "nosuch://host:1"], "argument --scheduler: 'nosuch://host:1'"),
    ("compare", ["--duration", "1e308"], "argument --duration/--dt: duration / dt = inf steps"),
    ("compare", ["--dt", "1", "--duration", "0.5"], "argument --dt: 1.0 s must not exceed --duration 0.5 s"),
    ("robustness", ["--dt", "nan"], "argument --dt: --dt must be finite and > 0, got 'nan'"),
    ("tune", ["--dt", "nan"], "argument --dt: --dt must be finite and > 0, got 'nan'"),
    ("tune", ["--duration", "inf"], "argument --duration: --duration must be finite and > 0"),
    ("robustness", ["--duration", "1e30", "--dt", "1e-12"], "argument --duration/--dt"),
    ("robustness", ["--percent", "nan"], "argument --percent: nan must be in [0, 100)"),
    ("robustness", ["--threads", "0"], "argument --threads: 0 must be from 1 to 1024"),
    ("robustness", ["--variant", "bogus"], "argument --variant: unknown reading 'bogus'"),
    ("robustness", ["--variant", "appendix-ii", "--model", "arm3"], "argument --variant: appendix-ii uses Appendix II"),
    ("tune", ["--popsize", "0"], "argument --popsize: --popsize must be a whole number from 1 to 1000"),
    ("tune", ["--samples", "-1"], "argument --samples: --samples must be a whole number from 0 to 1000000"),
    ("tune", ["--maxiter", "1.5"], "argument --maxiter: --maxiter must be a whole number from 1 to"),
    ("tune", ["--variant", "x"], "argument --variant: unknown reading 'x'"),
    ("readings", ["--horizons", "1e300"], "argument --horizons/--dt"),
    ("compare", ["--save-every", "99999999999999999999999"],
     "argument --save-every: --save-every must be a whole number from 1 to 9007199254740992"),
    ("tune", ["--maxiter", str(2 ** 63)], "argument --maxiter: --maxiter must be a whole number"),
    ("readings", ["--horizons", "10", "5000"], "argument --horizons: the longest, 5000 s at --dt "
                                               "0.0001, would hold about 29.1 GB"),
    ("hardware", ["--delays", "5000"], "argument --delays: [5000] must be whole numbers from 0 to 1000"),
    ("hardware", ["--threads", "0"], "argument --threads: 0 must be from 1 to 1024"),
    ("compare", ["--model", "nosuch"], "argument --model: no generated model named 'nosuch'"),
    ("compare", ["--model", "./nosuch"], "argument --model: no generated model at nosuch"),
    ("animate", ["nosuch.npz", "--out", "a.gif"], "argument RUN.npz: nosuch.npz: not a trajectory file"),
    ("animate", ["x.npz"], "the following arguments are required: --out"),
    ("report", [], "the following arguments are required: DIR"),
    ("derive", ["--links", "7"], "argument --links: invalid choice: 7"),
    ("derive", ["--name", "a b", "--urdf", "x.urdf"], "argument --name: 'a b' must be letters"),
    ("derive", ["--name", "n" * 300, "--urdf", "x.urdf"],
     "argument --name: 300 characters; at most 128"),
    ("readings", ["--horizons", "10", "--dt", "1e-9"], "at most 4.0 GB: a larger --dt"),
])
def test_bad_values_exit_2_with_one_line_naming_the_flag(tool, argv, needle, tmp_path, capsys,
                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    line = _exits_2(_main(tool), [*argv, *(["--out", "out"] if tool not in ("animate", "report", "derive") else [])],
                    capsys)
    assert needle in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_an_unreachable_scheduler_is_named_before_anything_runs():
    pytest.importorskip("distributed")
    from sim.studies.robustness.run import SchedulerError, connect

    with pytest.raises(SchedulerError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:1"):
        connect("tcp://127.0.0.1:1", timeout=1.0)


# --- rows: --out naming an existing file; --out in a read-only folder

OUT_TOOLS = [("compare", SHORT), ("robustness", [*SHORT, "--samples", "1", "--phi"]),
             ("tune", [*SHORT, "--maxiter", "1", "--popsize", "1", "--samples", "0"]),
             ("readings", ["--horizons", "0.05", "--dt", "1e-3", "--no-plots", "--quiet"]),
             ("hardware", ["--duration", "0.05", "--dt", "1e-3", "--profiles", "lab_2dof",
                           "--periods", "1e-3", "--no-plots", "--quiet"]),
             ("derive", ["--links", "1", "--quiet"])]


@pytest.mark.parametrize("tool, argv", OUT_TOOLS)
def test_out_naming_a_file_is_refused_before_any_work(tool, argv, tmp_path, capsys, monkeypatch):
    (tmp_path / "file").write_text("mine")
    import sim.engine.simulator as simulator

    monkeypatch.setattr(simulator.Simulator, "__init__", _no_simulation)
    line = _exits_2(_main(tool), [*argv, "--out", str(tmp_path / "file")], capsys)
    assert "--out" in line and ("not a folder" in line or "is a file" in line), line
    assert (tmp_path / "file").read_text() == "mine"


def _no_simulation(*args, **kwargs):
    raise AssertionError("a simulation started before --out was checked")


@pytest.mark.parametrize("tool, argv", OUT_TOOLS)
def test_out_in_a_read_only_folder_is_refused_before_any_work(tool, argv, tmp_path, capsys,
                                                              monkeypatch):
    import sim.engine.simulator as simulator

    monkeypatch.setattr(simulator.Simulator, "__init__", _no_simulation)
    line = _exits_2(_main(tool), [*argv, "--out", "/proc/armctl/out"], capsys)
    assert "--out" in line and "writable" in line, line
    (tmp_path / "ro").mkdir()
    with read_only(tmp_path / "ro"):
        line = _exits_2(_main(tool), [*argv, "--out", str(tmp_path / "ro" / "out")], capsys)
    assert "--out" in line and "writable" in line, line
    assert list((tmp_path / "ro").iterdir()) == []


def test_animate_checks_its_file_before_drawing(tmp_path, capsys):
    from sim.cli.animate import main
    from sim.compare import main as compare

    assert compare([*SHORT, "--case", "I", "--controller", "ismc", "--out", str(tmp_path / "r")]) == 0
    run = str(tmp_path / "r" / "trajectories" / "I_ismc.npz")
    capsys.readouterr()
    (tmp_path / "x.gif").mkdir()
    assert "is a folder" in _exits_2(main, [run, "--out", str(tmp_path / "x.gif")], capsys)
    assert "writable" in _exits_2(main, [run, "--out", "/proc/armctl/a.gif"], capsys)
    assert "--fps: 100000.0 frames/s must be from 0.01 to 1000" in _exits_2(
        main, [run, "--out", str(tmp_path / "a.gif"), "--fps", "1e5"], capsys)
    assert "exceed" in _exits_2(main, [run, "--out", str(tmp_path / "a.mp4"), "--speed", "1e-300"],
                                capsys)


# --- row: mkdir -p v/sub; echo x > v/notes.txt; python -m derive --out v

def test_derive_keeps_a_folder_of_the_users(tmp_path, capsys):
    from derive.__main__ import main

    folder = tmp_path / "v"
    (folder / "sub").mkdir(parents=True)
    (folder / "notes.txt").write_text("x")
    assert main(["--links", "2", "--out", str(folder), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "notes.txt" in err[0] and err[0].startswith("python -m derive: error:")
    assert (folder / "notes.txt").read_text() == "x" and (folder / "sub").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v"]


def test_derive_checks_out_before_deriving(tmp_path, capsys, monkeypatch):
    import derive.codegen.planar
    from derive.__main__ import main

    monkeypatch.setattr(derive.codegen.planar, "planar_arm", _no_simulation)
    (tmp_path / "file").write_text("x")
    for out in (tmp_path / "file", Path("/proc/armctl/model")):
        assert main(["--links", "1", "--out", str(out)]) == 2
        assert "--out" in capsys.readouterr().err


def test_derive_rechecks_the_folder_when_it_swaps_and_removes_only_its_files(tmp_path, capsys,
                                                                            monkeypatch):
    """A file added while the model was derived is never deleted: the swap is refused."""
    import derive.codegen.planar
    from derive.__main__ import main

    out = tmp_path / "arm1"
    assert main(["--links", "1", "--out", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    build = derive.codegen.planar.build_functions

    def build_and_meanwhile(*args, **kwargs):
        (out / "late.txt").write_text("written while deriving")
        return build(*args, **kwargs)
    monkeypatch.setattr(derive.codegen.planar, "build_functions", build_and_meanwhile)
    assert main(["--links", "1", "--out", str(out), "--quiet"]) == 2
    assert "late.txt" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != "late.txt"} == before
    assert (out / "late.txt").is_file() and sorted(p.name for p in tmp_path.iterdir()) == ["arm1"]


def test_derive_cleans_what_a_killed_derive_left(tmp_path):
    from derive.__main__ import main

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    stale = tmp_path / f".arm1.tmp-{dead}-00000000"
    stale.mkdir()
    (stale / "M.casadi").write_text("half")
    assert main(["--links", "1", "--out", str(tmp_path / "arm1"), "--quiet"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm1"]


# --- rows: SIGKILL of a 20 s run over an earlier 1 s run; timeout 60 ... leaves .o.tmp-PID-*

LONG = ["--case", "I", "--controller", "ismc", "--dt", "1e-4", "--save-every", "100",
        "--duration", "2000", "--no-plots", "--quiet"]


def _wait_for_run(out: Path, process, timeout: float = 120) -> Path:
    """The temporary folder of ``process`` once its trajectory file is being written."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None:
        for tmp in out.parent.glob(f".{out.name}.tmp-{process.pid}-*"):
            if any((tmp / "trajectories").glob(".I_ismc.*/t")):
                return tmp
        time.sleep(0.05)
    process.kill()
    pytest.fail(f"the run did not start: {process.communicate()[1][-2000:]}")


@pytest.fixture
def earlier(tmp_path):
    """An earlier 1 s study in ``res``, and ``start(*argv)``: a long study into ``res``,
    killed at the end of the test if it still runs."""
    env = {**os.environ}
    out = tmp_path / "res"
    done = subprocess.run([sys.executable, "-m", "sim.compare", *LONG[:-4], "--duration", "1",
                           "--no-plots", "--out", str(out)], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    started = []

    def start(*extra) -> subprocess.Popen:
        started.append(subprocess.Popen(
            [sys.executable, "-m", "sim.compare", *LONG, *extra, "--out", str(out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env))
        return started[-1]
    yield out, env, start
    for process in started:
        if process.poll() is None:
            process.kill()
            process.wait()


def _is_the_earlier_run(out: Path) -> None:
    assert json.loads((out / "results.json").read_text())["config"]["duration"] == 1.0
    with np.load(out / "trajectories" / "I_ismc.npz") as d:
        assert d["t"][-1] == pytest.approx(1.0)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_terminated_run_leaves_the_earlier_results_and_nothing_else(earlier, signum):
    out, env, start = earlier
    process = start()
    _wait_for_run(out, process)
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signum, err
    assert "Traceback" not in err and f"interrupted by {signal.Signals(signum).name}" in err, err
    _is_the_earlier_run(out)
    assert sorted(p.name for p in out.parent.iterdir()) == ["res"]


def _forks_of(pid: int) -> list[int]:
    """The child processes of ``pid`` running its own command line (forks, not a compiler)."""
    command = Path(f"/proc/{pid}/cmdline").read_bytes()
    forks = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            parent = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            if parent == pid and (stat.parent / "cmdline").read_bytes() == command:
                forks.append(int(stat.parent.name))
        except (OSError, IndexError, ValueError):
            continue
    return forks


def test_a_terminated_run_with_figures_ends_its_drawing_processes(earlier):
    """With figures, the drawing processes are forked before the study: a signal during the
    study ends them with the command, and nothing is left behind."""
    out, env, _ = earlier
    process = subprocess.Popen([sys.executable, "-m", "sim.compare",
                                *[a for a in LONG if a != "--no-plots"], "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        _wait_for_run(out, process)
        workers = _forks_of(process.pid)
        assert len(workers) == min(2, os.cpu_count() or 1)
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 128 + signal.SIGTERM and "Traceback" not in err, err
    _is_the_earlier_run(out)
    assert sorted(p.name for p in out.parent.iterdir()) == ["res"]
    for pid in workers:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_a_terminated_study_stops_the_runs_of_its_threads(earlier):
    """Three cases run on two threads, 2e8 steps each (a minute): SIGTERM reaches the main
    thread only, and the runs in the workers stop at their next chunk."""
    out, env, start = earlier
    process = start("--case", "I", "II", "III", "--duration", "20000")
    _wait_for_run(out, process)
    start = time.monotonic()
    process.terminate()
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signal.SIGTERM and "Traceback" not in err, err
    assert time.monotonic() - start < 10
    _is_the_earlier_run(out)
    assert sorted(p.name for p in out.parent.iterdir()) == ["res"]


def test_a_killed_run_leaves_the_earlier_results_and_the_next_run_cleans_up(earlier):
    out, env, start = earlier
    process = start()
    tmp = _wait_for_run(out, process)
    process.kill()
    process.wait()
    _is_the_earlier_run(out)
    assert tmp.is_dir()  # unmistakably partial: .res.tmp-PID-*
    done = subprocess.run([sys.executable, "-m", "sim.compare", *LONG[:-4], "--duration", "0.5",
                           "--no-plots", "--out", str(out)], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in out.parent.iterdir()) == ["res"]
    assert json.loads((out / "results.json").read_text())["config"]["duration"] == 0.5


def test_files_added_to_a_results_folder_are_never_replaced(tmp_path, capsys):
    from sim.compare import main

    out = tmp_path / "res"
    assert main([*SHORT, "--case", "I", "--controller", "lqrt", "--out", str(out)]) == 0
    (out / "my-notes.txt").write_text("mine")
    capsys.readouterr()
    line = _exits_2(main, [*SHORT, "--out", str(out)], capsys)
    assert "my-notes.txt, which armctl did not write" in line
    assert (out / "my-notes.txt").read_text() == "mine"


# --- row: python -m sim.compare --dt 0.05 --case I --controller lqrt (every run diverges, plots on)

def test_plots_of_a_study_where_every_run_diverged(tmp_path, capsys):
    import matplotlib.pyplot as plt

    from sim.compare import main

    assert main(["--dt", "0.05", "--force", "--case", "I", "--controller", "lqrt", "--quiet", "--out",
                 str(tmp_path / "res")]) == 0
    data = json.loads((tmp_path / "res" / "results.json").read_text())
    assert data["runs"][0]["error"] and "lqrt diverged in case I" in capsys.readouterr().out
    for name in ("fig5_case1_step_response.png", "fig7_mse.png", "fig9_eci.png", "report.html"):
        assert (tmp_path / "res" / name).stat().st_size > 5_000, name
    assert plt.get_fignums() == []  # no stray figures
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]


@pytest.mark.parametrize("tool", ["compare", "robustness", "tune", "readings", "hardware",
                                  "derive", "animate"])
def test_an_out_name_too_long_for_its_temporary_is_refused_before_any_work(tool, tmp_path, capsys,
                                                                          monkeypatch):
    """A 240-byte name is a valid file name, but not once the temporary sibling it is
    written under adds its suffix (the file system's limit is 255 bytes)."""
    monkeypatch.chdir(tmp_path)
    name = "a" * 240
    argv = ["--out", name]
    if tool == "animate":
        from sim.compare import main as compare

        assert compare([*SHORT, "--case", "I", "--controller", "ismc", "--out", "r"]) == 0
        capsys.readouterr()
        argv = ["r/trajectories/I_ismc.npz", "--out", name + ".gif"]
    line = _exits_2(_main(tool), argv, capsys)
    assert "argument --out" in line or "--out" in line, line
    assert "bytes; at most" in line, line
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(("a", ".a"))]


@pytest.mark.parametrize("command", [["-m", "sim.compare"], ["-m", "armctl", "compare"]])
def test_a_reader_that_goes_away_ends_the_command_quietly(command, tmp_path):
    """``python -m sim.compare ... | head -1``: exit 128 + SIGPIPE and no traceback."""
    import os
    import signal
    import subprocess
    import sys

    read, write = os.pipe()
    os.close(read)  # a reader that is already gone: the first line fails, every time
    try:
        done = subprocess.run([sys.executable, *command, *SHORT, "--case", "I", "--controller",
                               "ismc", "--out", str(tmp_path / "r")], stdout=write,
                              stderr=subprocess.PIPE, cwd=tmp_path, timeout=120)
    finally:
        os.close(write)
    err = done.stderr.decode()
    assert done.returncode == 128 + signal.SIGPIPE and "Traceback" not in err, err

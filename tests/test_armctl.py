"""The ``armctl`` command: one entry point over the ``python -m`` tools, started lazily;
progress bars on a terminal only, and never with ``--quiet``."""
import importlib
import io
import json
import subprocess
import sys

import pytest

from armctl.cli import COMMANDS, main

SHORT = ["--duration", "0.2", "--dt", "1e-3"]
HEAVY = ("numpy", "casadi", "scipy", "sympy", "matplotlib", "sim", "derive")


def test_help_lists_every_command_and_imports_no_library():
    code = ("import sys\nfrom armctl.cli import main\ntry:\n    main(['--help'])\n"
            "except SystemExit as e:\n    assert e.code == 0\n"
            f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == "[]"
    for name in COMMANDS:
        assert name in done.stdout


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_command_is_its_module_with_the_same_options(name, capsys):
    module = importlib.import_module(COMMANDS[name].module)
    with pytest.raises(SystemExit) as exc:
        main([name, "--help"])
    assert exc.value.code == 0
    ours = capsys.readouterr().out
    assert ours.startswith(f"usage: armctl {name}")
    with pytest.raises(SystemExit):
        module.main(["--help"])
    theirs = capsys.readouterr().out
    options = lambda text: sorted(w for w in text.split() if w.startswith("--"))  # noqa: E731
    assert options(ours) == options(theirs) and "--quiet" in options(ours)


def test_python_m_forms_remain():
    for module in ("sim.compare", "sim.robustness", "sim.tune", "sim.hardware", "sim.readings",
                   "sim.animate", "sim.report", "derive", "armctl"):
        done = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True,
                              text=True)
        assert done.returncode == 0 and done.stdout.startswith("usage:"), module


def test_compare_through_armctl(tmp_path, capsys):
    assert main(["compare", *SHORT, "--no-plots", "--quiet", "--out", str(tmp_path)]) == 0
    assert json.loads((tmp_path / "results.json").read_text())["config"]["duration"] == 0.2
    assert (tmp_path / "report.html").is_file()


@pytest.mark.parametrize("argv, needle", [
    (["bogus"], "argument COMMAND: invalid choice: 'bogus' (choose from 'compare', 'robustness'"),
    ([], "a COMMAND is required: compare, robustness, tune, hardware, readings, check, derive, animate, "
                                   "report"),
    (["compare", "--dt", "0"], "armctl compare: error: argument --dt: --dt must be finite and > 0"),
])
def test_bad_input_exits_2_with_one_line(argv, needle, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert needle in capsys.readouterr().err.strip().splitlines()[-1]


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("armctl 0.")


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.mark.parametrize("argv", [
    ["compare", *SHORT, "--no-plots", "--controller", "ismc"],
    ["robustness", *SHORT, "--samples", "2", "--controller", "ismc", "--case", "I", "--phi",
     "--no-plots"],
    ["tune", *SHORT, "--maxiter", "1", "--popsize", "1", "--samples", "0", "--no-plots"],
    ["derive", "--links", "1"],
])
def test_progress_on_a_terminal_and_none_with_quiet(argv, tmp_path, monkeypatch, capsys):
    out = ["--out", str(tmp_path / ("model" if argv[0] == "derive" else "res"))]
    for quiet in (False, True):
        terminal = _Terminal()
        monkeypatch.setattr(sys, "stderr", terminal)
        assert main([*argv, *out, *(["--quiet"] if quiet else [])]) == 0
        drawn = terminal.getvalue()
        assert ("\r" in drawn) != quiet, (quiet, drawn[-300:])
    capsys.readouterr()

"""Every command line, fuzzed: any argv exits 0 or 2, prints no traceback, and writes
nothing outside ``--out`` (issue 13, item 8).

Hypothesis draws each command's argv from every option of its parser: absent, a valid
value, or an invalid one (non-numbers, NaN, infinities, out of range, unknown choices,
files where folders belong and the reverse, unwritable places), plus now and then an
unknown token. Valid values keep runs tiny (a few steps at a coarse ``--dt``, one or two
samples, one generation); values that are valid but would start a long run are never
drawn (the commands cannot tell them from a wanted long run). Each command's ``main`` runs
in this process (``SystemExit`` caught), in a sandbox folder that is also ``HOME``; the
engine cache, ``XDG_CACHE_HOME`` and ``MPLCONFIGDIR`` live there too, and the engine runs in
the CasADi VM (``CC`` empty) so that no example waits for a compiler. After every example
the sandbox's file tree outside the ``--out`` path and the caches must be as before.
"""
from __future__ import annotations

import contextlib
import importlib
import io
import os
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

REPO = Path(__file__).resolve().parent.parent
CACHES = ("cache", "xdg-cache", "mpl")
FUZZ = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                suppress_health_check=list(HealthCheck))

# --- values -----------------------------------------------------------------------------

NOT_NUMBERS = ["nan", "inf", "-inf", "abc", "", "1e309", "0x10", "1,5", "--"]
NOT_WHOLE = ["1.5", "-1", "nan", "abc", "", "1e3", "99999999999999999999999"]
WORDS = ["bogus", "", "../up", "a b", "-x", "ismc;rm"]


def _bad(*extra):
    return st.sampled_from([*NOT_NUMBERS, *extra]).map(lambda v: [v])


def _one(*values):
    return st.sampled_from(values).map(lambda v: [v])


def _some(values, most: int = 3):
    return st.lists(st.sampled_from(values), min_size=1, max_size=most, unique=True)


# an option: (flag, valid values, invalid values); each strategy draws a list of tokens
def opt(flag, valid, invalid):
    return flag, valid, invalid


def _argv(options, defaults=(), forced=()):
    """A strategy of argv lists: ``defaults`` (short runs; a drawn option overrides them,
    argparse keeping the last), each option absent, valid or invalid, then ``forced``. One
    argv in three draws valid values only, so that the commands run as well as refuse."""
    def draw_option(option, only_valid: bool):
        flag, valid, invalid = option
        kinds = ["absent", "valid"] if only_valid else ["absent", "absent", "valid", "invalid"]
        if valid is None:  # no valid value worth drawing (it would wait or run long)
            kinds = [k for k in kinds if k != "valid"]
        return st.sampled_from(kinds).flatmap(lambda c: st.just([]) if c == "absent" else (
            (valid if c == "valid" else invalid).map(lambda values: [flag, *values])))

    def parts(only_valid: bool):
        stray = [[]] if only_valid else [[], [], ["--no-such-flag"], ["stray"]]
        return st.tuples(*[draw_option(o, only_valid) for o in options], st.sampled_from(stray))

    drawn = st.sampled_from([True, False, False]).flatmap(parts)
    return drawn.map(lambda ps: [*defaults, *[token for part in ps for token in part], *forced])


OUT_INVALID = _one("afile", "userdir", "/proc/armctl-fuzz", "afile/below", "")


def _out(name):
    """``--out``: a folder of this command's, or one inside a folder that holds only it."""
    return opt("--out", _one(name, f"{name}-parent/inner"), OUT_INVALID)


SHORT = [opt("--duration", _one("0.02", "0.01"), _bad("0", "-1", "1e308")),
         opt("--dt", _one("0.01", "0.001"), _bad("0", "-0.01", "1e308", "1e-320"))]
MODEL = opt("--model", _one("arm2", "arm3", "./model-copy"),
            _one("nosuch", "./nosuch", "afile", "userdir", "./broken-model", "", "/proc"))
HARDWARE = opt("--hardware", _one("ideal", "fits.toml"),
               _one("nosuch", "afile", "bad.toml", "userdir", "", "strict"))
CASES = opt("--case", _some(["I", "II", "III"]), _one("IV", "i", ""))
CONTROLLERS = opt("--controller", _some(["ismc", "oismc", "lqrt"]), _one("pid", "ISMC", ""))
VARIANT1 = opt("--variant", _one("paper", "ismc-inertia", "appendix-ii", "ismc-inertia+sine-start-zero"),
               _one(*WORDS, "paper+bogus", "all"))
SEED = opt("--seed", _one("0", "4294967295", "7"), _one("-1", "4294967296", "1.5", "abc", ""))

SHORT_RUN = ["--duration", "0.02", "--dt", "0.01"]
QUIET = ["--no-plots", "--quiet"]
SWEEPS = ["--profiles", "lab_2dof", "--torque-factors", "2", "--periods", "0.002", "--delays",
          "1", "--encoder-bits", "12", "--friction-factors", "1", "--phi"]

#: command -> (module, defaults drawn options override, options, tokens always last)
COMMANDS = {
    "compare": ("sim.cli.compare", [*SHORT_RUN, "--force"], [
        *SHORT, CASES, CONTROLLERS, MODEL, HARDWARE,
        opt("--variant", _some(["paper", "ismc-inertia", "appendix-ii", "oismc-eq9-sign", "all"], 2),
            _one(*WORDS, "paper+", "+")),
        opt("--save-every", _one("1", "3"), _one(*NOT_WHOLE, "0")),
        opt("--vm", st.just([]), st.just(["x"])), _out("compare-out")], QUIET),
    "readings": ("sim.cli.readings", ["--horizons", "0.02", "--dt", "0.01", "--controller", "ismc",
                                      "--gravity", "as-printed", "--variant", "ismc-inertia"], [
        opt("--horizons", _some(["0.02", "0.04"], 2), _bad("0", "-1", "1e308", "0.015")),
        opt("--dt", _one("0.01"), _bad("0", "1e308", "-1")),
        opt("--controller", _some(["ismc", "lqrt"], 1), _one("pid", "")),
        opt("--gravity", _some(["as-printed", "no-gravity", "hanging"], 1), _one("horizontal", "")),
        opt("--variant", _some(["ismc-inertia", "sine-start-zero"], 1), _one("paper", "bogus", "")),
        opt("--top", _one("1", "3"), _one(*NOT_WHOLE, "0")),
        opt("--model", _one("arm2"), _one("arm3", "nosuch", "./nosuch", "afile", "")),
        _out("readings-out")], [*QUIET, "--vm"]),
    "robustness": ("sim.cli.robustness", [*SHORT_RUN, "--force", "--samples", "1"], [
        opt("--samples", _one("1", "2"), _one(*NOT_WHOLE, "0", "10000000000000")),
        SEED, *SHORT, CASES, CONTROLLERS, VARIANT1, MODEL, HARDWARE,
        opt("--scheduler", None, _one("bogus", "tcp://127.0.0.1:0", "tcp://:8786",
                                              "tcp://127.0.0.1:70000", "nosuch://h:1",
                                              "tcp://[::1", "")),
        *[opt(flag, _one("0", "0.5"), _bad("-0.1", "1e308x"))
          for flag in ("--payload", "--sigma-q", "--sigma-dq", "--step-torque", "--sine-torque",
                       "--noise-torque")],
        opt("--percent", _one("0", "20", "99.9"), _bad("100", "-1", "150")),
        opt("--noise-cutoff", _one("5", "0.1"), _bad("0", "-5")),
        opt("--phi", _one("0.1"), _bad("0", "-1")),
        opt("--threads", _one("1", "2"), _one(*NOT_WHOLE, "0", "100000")),
        opt("--lanes", _one("fast", "exact", "off"), _one("slow", "")),
        _out("robustness-out")], QUIET),
    "tune": ("sim.cli.tune", [*SHORT_RUN, "--maxiter", "1", "--popsize", "1", "--samples", "0"], [
        SEED, *SHORT, VARIANT1, MODEL, HARDWARE,
        opt("--maxiter", _one("1"), _one(*NOT_WHOLE, "0")),
        opt("--popsize", _one("1", "2"), _one(*NOT_WHOLE, "0", "1001")),
        opt("--samples", _one("0", "2"), _one(*NOT_WHOLE, "1000001")),
        _out("tune-out")], QUIET),
    "hardware": ("sim.cli.hardware", ["--duration", "0.02", "--dt", "0.001", *SWEEPS], [
        opt("--duration", _one("0.02"), _bad("0", "-1", "1e308")),
        opt("--dt", _one("0.001"), _bad("0", "1e308", "-1")),
        CASES, CONTROLLERS, opt("--model", _one("arm2"), _one("nosuch", "afile", "")),
        opt("--profiles", _one("lab_2dof", "strict"), _one("nosuch", "afile", "bad.toml", "")),
        opt("--torque-factors", _one("2"), _bad("0", "-1")),
        opt("--periods", _one("0.002"), _bad("0", "0.0015", "1", "-1")),
        opt("--delays", _one("0", "1"), _one(*NOT_WHOLE, "1001")),
        opt("--encoder-bits", _one("12"), _one(*NOT_WHOLE, "0", "53")),
        opt("--friction-factors", _one("0", "1"), _bad("-1")),
        opt("--boundary-layer", _one("0", "0.01"), _bad("-1")),
        opt("--phi", st.just([]), _bad("0", "-1")),
        opt("--threads", _one("1"), _one(*NOT_WHOLE, "0", "100000")),
        opt("--lanes", _one("exact", "off"), _one("slow", "")),
        _out("hardware-out")], QUIET),
    "animate": ("sim.cli.animate", [], [
        opt("--fps", _one("20", "5"), _bad("0", "-1", "1e9", "1e-300")),
        opt("--speed", _one("1", "4"), _bad("0", "-1", "1e-300")),
        opt("--out", _one("anim.gif", "anim.html"),
            _one("anim.txt", "userdir", "afile/x.gif", "/proc/x.gif", "", "nodir/x.gif")),
        opt("--quiet", st.just([]), st.just(["x"]))], []),
    "report": ("sim.cli.report", [], [opt("--quiet", st.just([]), st.just(["x"]))],
               ["--no-plots"]),
    "derive": ("derive.__main__", ["--out", "model"], [
        opt("--links", _one("1", "2"), _one(*NOT_WHOLE, "0", "4")),
        opt("--q1-zero", _one("horizontal", "hanging"), _one("sideways", "")),
        opt("--urdf", _one("arm.urdf"), _one("nosuch.urdf", "afile", "userdir", "")),
        opt("--base", _one("base"), _one("nosuch", "")),
        opt("--tip", _one("tip"), _one("nosuch", "")),
        opt("--name", _one("fuzzed"), _one(*WORDS)),
        opt("--out", _one("model", "model-parent/inner"), OUT_INVALID)], ["--quiet"]),
}
#: Where a command writes without ``--out``.
DEFAULT_OUT = {"compare": "results", "readings": "results/readings",
               "robustness": "results/robustness", "tune": "results/tune",
               "hardware": "results/hardware"}
# positional arguments drawn before the options
POSITIONAL = {
    "animate": st.lists(st.sampled_from(["run.npz", "nosuch.npz", "afile", "userdir",
                                         "study/results.json"]), min_size=0, max_size=2),
    "report": st.sampled_from([["study"], ["nosuch"], ["afile"], ["userdir"], [],
                               ["study", "more"]]),
}


# --- the sandbox --------------------------------------------------------------------------

def _tree(root: Path, skip: set[Path]) -> dict[str, bytes | None]:
    """Every path under ``root`` but ``skip`` (and what is below them): its bytes for a
    file, None for a folder."""
    out = {}
    for folder, dirs, files in os.walk(root):
        here = Path(folder)
        dirs[:] = [d for d in dirs if here / d not in skip]
        for name in dirs:
            out[str((here / name).relative_to(root))] = None
        for name in files:
            path = here / name
            if path not in skip:
                out[str(path.relative_to(root))] = path.read_bytes() if path.stat().st_size < 1 << 16 \
                    else path.stat().st_size
    return out


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory):
    """A folder with the fixtures argv can name: a file, a folder of the user's, a broken
    profile, a copy of a model and a broken one, a URDF, and a study's results."""
    root = tmp_path_factory.mktemp("fuzz")
    (root / "afile").write_text("not a folder, not a model\n")
    (root / "userdir").mkdir()
    (root / "userdir" / "notes.txt").write_text("the user's own\n")
    (root / "bad.toml").write_text("[actuator]\ntorque_limit = -1\n")
    (root / "fits.toml").write_text("[actuator]\ntorque_limit = 50\n[controller]\nperiod = 0.01\n"
                                    "delay = 1\n[sensor]\nencoder_counts = 4096\n")
    shutil.copytree(REPO / "generated" / "arm2", root / "model-copy")
    shutil.copytree(REPO / "generated" / "arm2", root / "broken-model")
    (root / "broken-model" / "manifest.json").write_text("{}\n")
    shutil.copy(REPO / "models" / "paper_arm2.urdf", root / "arm.urdf")
    for name in CACHES:
        (root / name).mkdir()
    env = {"HOME": str(root), "ARMCTL_CACHE": str(root / "cache"),
           "XDG_CACHE_HOME": str(root / "xdg-cache"), "MPLCONFIGDIR": str(root / "mpl"), "CC": ""}
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    cwd = os.getcwd()
    os.chdir(root)
    try:
        code, _, err = _call("sim.cli.compare", ["--duration", "0.02", "--dt", "0.01", "--case",
                                                 "I", "--controller", "ismc", "--no-plots",
                                                 "--quiet", "--out", "study"])
        assert code == 0, err
        shutil.copy(root / "study" / "trajectories" / "I_ismc.npz", root / "run.npz")
        yield root
    finally:
        os.chdir(cwd)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _call(module: str, argv: list[str]) -> tuple[int, str, str]:
    main = importlib.import_module(module).main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exit_:
            if isinstance(exit_.code, int) and exit_.code > 128:  # a signal: stop the test
                raise KeyboardInterrupt from exit_
            code = exit_.code
    return (0 if code is None else code), out.getvalue(), err.getvalue()


def _unchanged(root: Path, before: dict, after: dict, skip: set[Path], argv) -> None:
    """Nothing outside ``skip`` changed, but for new (empty) folders that hold an out path."""
    holders = {str(parent.relative_to(root)) for path in skip if path.is_relative_to(root)
               for parent in path.parents if parent != root and parent.is_relative_to(root)}
    new = {k for k in set(after) - set(before) if not (k in holders and after[k] is None)}
    changed = [k for k in before if before[k] != after.get(k, "gone")]
    assert not new and not changed, (argv, sorted(new), changed)


def _targets(root: Path, command: str, argv: list[str]) -> set[Path]:
    """The paths a run may write: its ``--out`` (or report's DIR) and the caches."""
    skip = {root / name for name in CACHES}
    outs = [argv[i + 1] for i, token in enumerate(argv[:-1]) if token == "--out"][-1:]
    if not outs and command in DEFAULT_OUT:
        outs = [DEFAULT_OUT[command]]
    if command == "report":
        outs += [t for t in argv if not t.startswith("-")]
    for text in outs:
        path = (root / text) if text else root
        skip.add(path)
    return skip


def _check(root: Path, command: str, argv: list[str]) -> None:
    module = COMMANDS[command][0]
    skip = _targets(root, command, argv)
    before = _tree(root, skip)
    code, _, err = _call(module, argv)
    assert code in (0, 2), (argv, code, err[-2000:])
    assert "Traceback" not in err, (argv, err[-2000:])
    if code == 2:
        errors = [line for line in err.splitlines() if "error:" in line]
        assert len(errors) == 1, (argv, err)
    _unchanged(root, before, _tree(root, skip), skip, argv)


def _fuzz(command: str):
    _, defaults, options, forced = COMMANDS[command]
    argv = _argv(options, defaults, forced)
    if command in POSITIONAL:
        argv = st.tuples(POSITIONAL[command], argv).map(lambda pair: pair[0] + pair[1])

    @FUZZ
    @given(argv=argv)
    def run(sandbox, argv):
        _check(sandbox, command, argv)
    return run


test_compare_argv = _fuzz("compare")
test_readings_argv = _fuzz("readings")
test_robustness_argv = _fuzz("robustness")
test_tune_argv = _fuzz("tune")
test_hardware_argv = _fuzz("hardware")
test_animate_argv = _fuzz("animate")
test_report_argv = _fuzz("report")
test_derive_argv = _fuzz("derive")


@FUZZ
@given(command=st.sampled_from(sorted(COMMANDS)), data=st.data())
def test_armctl_argv(sandbox, command, data):
    """``armctl COMMAND ...`` is the command's own argv; the top level takes only commands."""
    armctl = importlib.import_module("armctl.cli")
    head = data.draw(st.sampled_from([[command], [command], ["bogus"], [], ["--version"]]))
    _, defaults, options, forced = COMMANDS[command]
    tail = data.draw(_argv(options, defaults, forced)) if head == [command] else []
    if head == [command] and command in POSITIONAL:
        tail = data.draw(POSITIONAL[command]) + tail
    skip = _targets(sandbox, command, tail)
    before = _tree(sandbox, skip)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = armctl.main(head + tail)
        except SystemExit as exit_:
            code = 0 if exit_.code is None else exit_.code
    assert code in (0, 2) and "Traceback" not in err.getvalue(), (head + tail, code, err.getvalue())
    _unchanged(sandbox, before, _tree(sandbox, skip), skip, head + tail)

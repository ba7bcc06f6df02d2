"""Issue 13, the rows about the library: manifests checked whole, run inputs checked, the
engine cache degrading, a failed build or load, and memory that does not grow.

Each test names the row of the issue's table it keeps fixed.
"""
import json
import os
import shutil
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest

from sim.core.model import (
    GENERATED_DIR,
    ManifestError,
    ModelNotGeneratedError,
    StaleModelError,
    load_model,
)
from sim.core.scenarios import paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller
from tests.read_only import read_only

CASE = paper_cases()["I"]


@pytest.fixture
def copy(tmp_path):
    """A copy of generated/arm2 to break."""
    folder = tmp_path / "arm2"
    shutil.copytree(GENERATED_DIR / "arm2", folder)
    return folder


def _edit(folder, change):
    path = folder / "manifest.json"
    manifest = json.loads(path.read_text())
    change(manifest)
    path.write_text(json.dumps(manifest))


# --- row: echo '{}' > generated/arm2/manifest.json (also [], truncated); a files entry removed

@pytest.mark.parametrize("text, needle", [
    ("{}", "the manifest has no 'model', 'links', 'files'"),
    ("[]", "must be a JSON object, got a list"),
    ("null", "must be a JSON object, got null"),
    ('{"files": {', "is not valid JSON"),
    ("\xff\xfe", "is not valid JSON"),
])
def test_a_broken_manifest_is_named_with_its_problem(copy, text, needle):
    (copy / "manifest.json").write_bytes(text.encode("latin-1"))
    with pytest.raises(ManifestError) as err:
        load_model(copy)
    message = str(err.value)
    assert isinstance(err.value, ValueError) and len(message.splitlines()) == 1
    assert str(copy / "manifest.json") in message and needle in message, message


@pytest.mark.parametrize("change, needle", [
    (lambda m: m["files"].pop("G.casadi"), "functions['G'] names G.casadi, which files does not list"),
    (lambda m: m["files"].pop("arm2.c"), "c_source names arm2.c"),
    (lambda m: m.pop("parameters"), "has no 'parameters'"),
    (lambda m: m.update(links="2"), "['links'] must be a whole number"),
    (lambda m: m.update(links=True), "['links'] must be a whole number"),
    (lambda m: m["parameters"][0].pop("kind"), "parameters[0] has no 'kind'"),
    (lambda m: m["parameters"][1].update(default=None), "parameters[1]['default'] must be a number"),
    (lambda m: m.update(state=["q1"]), "state must list 4 names"),
    (lambda m: m["functions"].pop("f"), "functions has no 'f'"),
    (lambda m: m["files"].update({"G.casadi": "not a hash"}), "must be a SHA-256"),
    (lambda m: m["files"].update({"../arm3/G.casadi": "0" * 64}), "not a file name of the folder"),
    (lambda m: m["functions"]["M"]["inputs"][0].update(shape=[3, 1]), "functions['M'] records inputs"),
])
def test_a_manifest_whose_records_do_not_hold_is_refused(copy, change, needle):
    _edit(copy, change)
    with pytest.raises(ManifestError, match=None) as err:
        load_model(copy)
    assert needle in str(err.value) and str(copy / "manifest.json") in str(err.value), str(err.value)


def test_every_file_in_the_folder_must_be_listed(copy):
    (copy / "extra.txt").write_text("x")
    with pytest.raises(ManifestError, match="holds extra.txt, which files does not list"):
        load_model(copy)
    (copy / "extra.txt").unlink()
    (copy / "sub").mkdir()
    with pytest.raises(ManifestError, match="holds sub"):
        load_model(copy)


def test_listed_files_must_be_there_and_unchanged(copy):
    (copy / "V.casadi").unlink()
    with pytest.raises(ModelNotGeneratedError, match="V.casadi is missing"):
        load_model(copy)
    shutil.copy(GENERATED_DIR / "arm2" / "V.casadi", copy / "V.casadi")
    (copy / "arm2.c").write_text("/* changed */\n")
    with pytest.raises(StaleModelError, match="arm2.c does not match"):
        load_model(copy)


def test_every_generated_model_passes():
    for manifest in sorted(GENERATED_DIR.glob("*/manifest.json")):
        assert load_model(manifest.parent.name).n >= 1


def test_the_cli_names_the_manifest_under_model(copy, tmp_path, capsys):
    from sim.compare import main

    (copy / "manifest.json").write_text("{}")
    with pytest.raises(SystemExit) as exc:
        main(["--model", str(copy), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1
    assert "argument --model: " in err[0] and "manifest.json" in err[0]


# --- row: --model ../generated/arm2 accepted as a "name"

def test_model_names_and_paths_get_their_own_messages(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copytree(GENERATED_DIR / "arm2", tmp_path / "mine")
    assert load_model("./mine").n == 2 and load_model(tmp_path / "mine").n == 2
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path / "sub")
    assert load_model("../mine").n == 2
    with pytest.raises(ModelNotGeneratedError, match=r"no generated model named 'mine' in .* or the "
                                                     r"current folder \(the committed ones: arm2, "
                                                     r".*`armctl derive --urdf FILE --out DIR`"):
        load_model("mine")
    with pytest.raises(ModelNotGeneratedError, match=r"no generated model at \.\./nosuch"):
        load_model("../nosuch")


# --- row: Simulator.simulate(p=[nan, ...]), negative mass, x0 of 1000 entries

@pytest.fixture(scope="module")
def ismc_sim(tmp_path_factory):
    model = load_model("arm2")
    ctl = design_controller("ismc", model, resolve_reading("paper"))
    return Simulator(model, ctl, SimulationSettings(dt=1e-3, duration=0.05),
                     cache=tmp_path_factory.mktemp("cache"))


@pytest.mark.parametrize("kwargs, needle", [
    ({"p": [np.nan, 2, 0.5, 0.5, 0, 9.81]}, "p: parameter m1 = nan kg (mass) must be finite and > 0"),
    ({"p": [1, -2, 0.5, 0.5, 0, 9.81]}, "p: parameter m2 = -2.0 kg (mass) must be finite and > 0"),
    ({"p": [1, 2, 0.0, 0.5, 0, 9.81]}, "p: parameter l1 = 0.0 m (length) must be finite and > 0"),
    ({"p": [1, 2, 0.5, 0.5, -1, 9.81]}, "parameter mp = -1.0 kg (payload) must be finite and >= 0"),
    ({"p": [1, 2, 0.5]}, "p must have shape (6,): ['m1', 'm2', 'l1', 'l2', 'mp', 'g'] (kg, kg, m, m, kg, m/s^2)"),
    ({"x0": np.zeros(1000)}, "x0 (initial state [q, dq] (rad, rad/s)) must have shape (4,), got (1000,)"),
    ({"r": np.full(8, np.inf)}, "r (references, [offset, amplitude, omega, phase] per link (rad, rad, "
                                "rad/s, rad)) must be finite: entry 0 is inf"),
    ({"d": [0, 1, np.nan, 1] * 2}, "d (torque disturbance, [step, t_on, sine, omega] per joint "
                                   "(N m, s, N m, rad/s)) must be finite: entry 2 is nan"),
    ({"d": ["a"] * 8}, "d (torque disturbance"),
])
def test_run_inputs_are_checked_and_named(ismc_sim, kwargs, needle):
    args = {"x0": CASE.x0, "r": reference_input(CASE), **kwargs}
    with pytest.raises(ValueError) as err:
        ismc_sim.simulate(**args)
    assert needle in str(err.value) and len(str(err.value).splitlines()) == 1, str(err.value)


def test_exogenous_rows_must_be_finite(tmp_path):
    model = load_model("arm2")
    ctl = design_controller("lqrt", model, resolve_reading("paper"))
    sim = Simulator(model, ctl, SimulationSettings(dt=1e-3, duration=0.02), exogenous=True,
                    cache=tmp_path)
    w = np.zeros((20, 6))
    w[7, 4] = np.inf
    with pytest.raises(ValueError, match=r"w \(per-step .*\) must be finite: step 7"):
        sim.simulate(CASE.x0, reference_input(CASE), w=w)


def test_a_valid_parameter_vector_is_the_models_own(ismc_sim):
    a = ismc_sim.simulate(CASE.x0, reference_input(CASE))
    b = ismc_sim.simulate(CASE.x0, reference_input(CASE), p=ismc_sim.model.p.tolist())
    np.testing.assert_array_equal(a.x, b.x)


# --- row: ARMCTL_CACHE under /proc or naming a file; a read-only cache missing the entry

def _compare_in(cache, tmp_path, name):
    """``python -m sim.compare`` (one short run) with ``ARMCTL_CACHE=cache``."""
    out = tmp_path / name
    env = {**os.environ, "ARMCTL_CACHE": str(cache)}
    done = subprocess.run([sys.executable, "-m", "sim.compare", "--duration", "0.05", "--dt",
                           "1e-3", "--case", "I", "--controller", "ismc", "--no-plots", "--out",
                           str(out)], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    return done.stderr, out / "trajectories" / "I_ismc.npz"


def test_an_unusable_cache_gives_one_notice_and_the_same_results(tmp_path):
    _, good = _compare_in(tmp_path / "good-cache", tmp_path, "good")  # not in --out: the swap
    # would keep the results aside (the cache's files appear in --out while the run writes)
    (tmp_path / "a-file").write_text("x")
    for where, name in [("/proc/armctl-cache", "proc"), (tmp_path / "a-file", "file"),
                        (tmp_path / "a-file" / "below", "below")]:
        err, traj = _compare_in(where, tmp_path, name)
        notices = [line for line in err.splitlines() if "engine cache" in line]
        assert len(notices) == 1 and "cannot be written" in notices[0], err
        with np.load(good) as a, np.load(traj) as b:
            np.testing.assert_array_equal(a["q"], b["q"])


def test_a_read_only_cache_is_used_and_a_missing_entry_falls_back(tmp_path):
    model = load_model("arm2")
    cache = tmp_path / "cache"
    settings = SimulationSettings(dt=1e-3, duration=0.05)
    ismc = design_controller("ismc", model, resolve_reading("paper"))
    lqrt = design_controller("lqrt", model, resolve_reading("paper"))
    first = Simulator(model, ismc, settings, cache=cache).simulate(CASE.x0, reference_input(CASE))
    fresh = Simulator(model, lqrt, settings, cache=tmp_path / "other").simulate(
        CASE.x0, reference_input(CASE))
    before = sorted(p.name for p in cache.iterdir())
    with read_only(cache):
        hit = Simulator(model, ismc, settings, cache=cache)  # read from it
        assert hit.cache_hit
        np.testing.assert_array_equal(hit.simulate(CASE.x0, reference_input(CASE)).x, first.x)
        with pytest.warns(RuntimeWarning, match="cannot be written") as notices:
            missing = Simulator(model, lqrt, settings, cache=cache)
        assert len(notices) == 1 and missing.backend == "compiled"
        np.testing.assert_array_equal(missing.simulate(CASE.x0, reference_input(CASE)).x, fresh.x)
    assert sorted(p.name for p in cache.iterdir()) == before


# --- row: python -m sim.compare --dt 1e-7: "compiled ... but could not load it back"

def test_a_library_that_does_not_load_is_removed_and_the_run_falls_back(tmp_path, monkeypatch):
    import ctypes

    from sim.engine.backends import cache as cache_module

    real = ctypes.CDLL

    def failing(path, *args, **kwargs):
        if str(path).startswith(str(tmp_path)):
            raise OSError(f"{path}: failed to map segment from shared object")
        return real(path, *args, **kwargs)

    monkeypatch.setattr(cache_module.ctypes, "CDLL", failing)
    model = load_model("arm2")
    ctl = design_controller("ismc", model, resolve_reading("paper"))
    with pytest.warns(RuntimeWarning, match="could not load it: .*failed to map segment.*virtual "
                                            "machine") as notices:
        sim = Simulator(model, ctl, SimulationSettings(dt=1e-3, duration=0.05), cache=tmp_path)
    assert len(notices) == 1 and sim.backend == "vm"
    assert not list(tmp_path.glob("*.so")) and not list(tmp_path.glob("*.json"))
    assert sim.simulate(CASE.x0, reference_input(CASE)).status.completed


def test_a_step_count_nothing_can_hold_is_refused_before_compiling(tmp_path, monkeypatch):
    import shutil as shutil_module

    from sim.compare import main

    usage = shutil_module.disk_usage(tmp_path)
    monkeypatch.setattr(shutil_module, "disk_usage", lambda p: usage._replace(free=10**10))
    with pytest.raises(SystemExit) as exc:  # 1e8 steps a run: the trajectories do not fit
        main(["--dt", "1e-7", "--out", str(tmp_path / "out"), "--no-plots"])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:  # 2**53 steps and more: the engine cannot count them
        main(["--duration", "1e12", "--dt", "1e-7", "--out", str(tmp_path / "out")])
    assert exc.value.code == 2 and not (tmp_path / "out").exists()


def test_the_step_count_does_not_shape_the_compiled_library(tmp_path):
    """The library is the same for 50 steps and for 10**8: a long run needs no bigger code and
    no bigger allocation at load (the old failure was a 5.4 GB allocation at load)."""
    model = load_model("arm2")
    ctl = design_controller("ismc", model, resolve_reading("paper"))
    Simulator(model, ctl, SimulationSettings(dt=1e-7, duration=0.00001), cache=tmp_path)
    long = Simulator(model, ctl, SimulationSettings(dt=1e-7, duration=10.0), cache=tmp_path)
    assert long.cache_hit and len(list(tmp_path.glob("*.so"))) == 1


# --- rows: compare --duration 2000 (bad_alloc at 7.4 GB); robustness --samples 100000000

def _peak_rss_mb(argv, tmp_path) -> float:
    """Peak resident memory (MB) of ``python -m sim.compare ARGV`` in a child of its own."""
    code = ("import resource, subprocess, sys\n"
            f"subprocess.run([sys.executable, '-m', 'sim.compare', *{argv!r}], check=True,\n"
            "               stdout=subprocess.DEVNULL)\n"
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return float(done.stdout.strip().splitlines()[-1])


def test_a_long_horizon_does_not_grow_memory(tmp_path):
    """Ten times the steps (2e5 -> 2e6, every sample kept) must not cost the memory of a
    trajectory held whole (2e6 samples x 9 values x 8 B = 144 MB): the engine runs in chunks
    and streams the samples to the file."""
    base = ["--case", "I", "--controller", "ismc", "--dt", "1e-4", "--no-plots", "--quiet"]
    short = _peak_rss_mb([*base, "--duration", "20", "--out", "short"], tmp_path)
    long = _peak_rss_mb([*base, "--duration", "200", "--out", "long"], tmp_path)
    with np.load(tmp_path / "long" / "trajectories" / "I_ismc.npz") as d:
        assert d["t"].shape == (2_000_001,)
    assert long - short < 40, (short, long)


def test_a_huge_study_allocates_nothing_per_sample_up_front(tmp_path, monkeypatch):
    """10**8 samples: the run starts at once (no up-front draws), holds one chunk at a time,
    and, interrupted, leaves nothing behind."""
    import shutil as shutil_module

    from sim.robustness import main
    from sim.studies.robustness.records import SampleRecords

    usage = shutil_module.disk_usage(tmp_path)
    monkeypatch.setattr(shutil_module, "disk_usage", lambda p: usage._replace(free=10**15))
    stored = []

    def store(self, indices, result):
        stored.append(list(indices))
        if len(stored) == 3:
            raise KeyboardInterrupt  # as Ctrl-C would, after three chunks
    monkeypatch.setattr(SampleRecords, "store", store)
    tracemalloc.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            main(["--samples", "100000000", "--duration", "0.02", "--dt", "0.01", "--force", "--case", "I",
                  "--controller", "lqrt", "--no-plots", "--quiet", "--out", str(tmp_path / "o")])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert stored == [list(range(32 * k, 32 * (k + 1))) for k in range(3)]
    assert peak < 50_000_000, peak  # one float per sample alone would be 800 MB
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_study_that_cannot_fit_on_the_disk_is_refused_at_once(tmp_path, capsys):
    from sim.robustness import main

    with pytest.raises(SystemExit) as exc:
        main(["--samples", "100000000000", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1
    assert "argument --samples: 100000000000 samples need about" in err[0], err


def test_any_chunk_of_a_study_is_rebuilt_alone():
    from sim.studies.robustness.run import evaluate_chunk, run_robustness
    from sim.studies.robustness.spec import RobustnessSpec

    spec = RobustnessSpec(samples=10**9, seed=3, dt=1e-2, duration=0.1)
    far = evaluate_chunk(spec, ["II"], ["ismc"], range(10**9 - 2, 10**9))
    again = evaluate_chunk(spec, ["II"], ["ismc"], [10**9 - 1])
    assert far["ismc"]["II"][1] == again["ismc"]["II"][0]
    small = RobustnessSpec(samples=6, seed=3, dt=1e-2, duration=0.1)
    whole = run_robustness(small, ["II"], ["ismc"], chunk=6)
    assert evaluate_chunk(small, ["II"], ["ismc"], range(4, 6))["ismc"]["II"] == whole["ismc"]["II"][4:]


def test_progress_is_shown_on_a_terminal(tmp_path, monkeypatch, capsys):
    from sim.robustness import main

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(["--samples", "2", "--duration", "0.02", "--dt", "0.01", "--force", "--case", "I",
                 "--controller", "lqrt", "--no-plots", "--phi", "--out", str(tmp_path / "o")]) == 0
    assert "runs" in capsys.readouterr().err

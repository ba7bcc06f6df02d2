"""Scenario files: what they build (the paper's cases bit for bit, via points, recordings)
and every way a file can be refused, with its one line."""
from __future__ import annotations

import dataclasses
import math
import pickle
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from armctl.base.npz import write_npz
from sim.core.model import load_model
from sim.core.references import Recorded, ViaPoints
from sim.core.scenario_file import ScenarioFileError, load_scenarios
from sim.core.scenarios import LinkReference, paper_cases

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "scenarios"

HOLD2 = '\n[case.joints.joint2]\nkind = "hold"\n'
BASE = '[[case]]\nname = "a"\n[case.joints.joint1]\nkind = "step"\ntarget = 0.5\n' + HOLD2


@pytest.fixture(scope="module")
def arm3():
    return load_model("arm3")


def _limited(model, lower, upper, velocity):
    """``model`` with URDF-style position and velocity limits on every joint."""
    joints = [{"limit": {"lower": lo, "upper": hi, "velocity": v}}
              for lo, hi, v in zip(lower, upper, velocity)]
    return dataclasses.replace(model, manifest={**model.manifest, "joints": joints})


def _write(folder: Path, text: str, name: str = "s.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def _refusal(path: Path, model, **kwargs) -> str:
    with pytest.raises(ScenarioFileError) as info:
        load_scenarios(path, model, **kwargs)
    message = str(info.value)
    assert "\n" not in message
    return message


def _joint1(body: str) -> str:
    """A case whose joint1 table is ``body`` and whose joint2 holds."""
    return f'[[case]]\nname = "a"\n[case.joints.joint1]\n{body}\n{HOLD2}'


# -- what a file builds ---------------------------------------------------------------------

def test_the_paper_cases_read_from_a_file_are_the_paper_cases(tmp_path, arm2):
    text = ""
    for case in paper_cases(2).values():
        text += f'[[case]]\nname = "{case.name}"\ndescription = "{case.description}"\n'
        for i, (ref, start) in enumerate(zip(case.references, case.q0), start=1):
            text += f"[case.joints.joint{i}]\nstart = {start!r}\n"
            if ref.is_step:
                text += f'kind = "step"\ntarget = {ref.offset!r}\n'
            else:
                text += (f'kind = "sine"\namplitude = {ref.amplitude!r}\n'
                         f"frequency = {ref.omega!r}\n")
    read = load_scenarios(_write(tmp_path, text), arm2)
    assert read.cases == paper_cases(2)
    assert list(read.cases) == ["I", "II", "III"]
    assert read.duration is None and read.dt is None
    assert not any(case.streamed for case in read.cases.values())


def test_joints_by_index_defaults_and_generated_descriptions(tmp_path, arm3):
    text = ('duration = 4.0\ndt = 1e-3\n[[case]]\nname = "III-like"\n'
            '[case.joints.3]\nkind = "step"\nstart = 0.0\ntarget = 0.7854\n'
            '[case.defaults]\nkind = "sine"\namplitude = 0.7854\nstart = 1.5707963267948966\n')
    read = load_scenarios(_write(tmp_path, text), arm3)
    assert (read.duration, read.dt) == (4.0, 1e-3)
    case = read.cases["III-like"]
    paper = paper_cases(3)["III"]
    assert case.references == paper.references and case.q0 == paper.q0
    assert case.description == ("joint1: 0 + 0.7854 sin(1 t + 0) rad; joint2: 0 + 0.7854 "
                                "sin(1 t + 0) rad; joint3: step to 0.7854 rad")
    assert case.step_links == [2] and not case.streamed


def test_starts_default_to_the_reference_at_zero_and_hold_to_the_design_pose(tmp_path, arm2):
    text = ('[[case]]\nname = "a"\n[case.joints.joint1]\nkind = "sine"\noffset = 0.1\n'
            'amplitude = 0.2\nphase = 0.5\n[case.joints.joint2]\nkind = "points"\n'
            'times = [1.0, 2.0]\npositions = [0.3, 0.4]\nshape = "quintic"\n'
            '[[case]]\nname = "b"\n[case.defaults]\nkind = "hold"\n')
    read = load_scenarios(_write(tmp_path, text), arm2)
    assert read.cases["a"].q0 == (0.1 + 0.2 * math.sin(0.5), 0.3)
    assert read.cases["a"].streamed
    assert read.cases["a"].references[1] == ViaPoints((1.0, 2.0), (0.3, 0.4), "quintic")
    assert read.cases["b"].q0 == (0.0, 0.0)  # the centre of the range, 0 without limits
    assert read.cases["b"].references == (LinkReference(offset=0.0),) * 2
    assert read.cases["b"].step_links == []
    limited = _limited(arm2, [0.2, -1.0], [1.0, 0.0], [5, 5])
    hold = _write(tmp_path, '[[case]]\nname = "b"\n[case.defaults]\nkind = "hold"\n', "h.toml")
    assert load_scenarios(hold, limited).cases["b"].q0 == (0.6, -0.5)


def test_the_shipped_examples_load_and_the_recording_is_what_its_file_says(arm2):
    points = load_scenarios(EXAMPLES / "arm2_points.toml", arm2)
    assert list(points.cases) == ["pick", "sweep"]
    assert (points.duration, points.dt) == (10.0, 1e-4)
    assert all(case.streamed for case in points.cases.values())
    assert {r.shape for c in points.cases.values() for r in c.references
            if isinstance(r, ViaPoints)} == {"minimum-jerk", "quintic"}
    recorded = load_scenarios(EXAMPLES / "arm2_recorded.toml", arm2)
    replay = recorded.cases["replay"]
    assert all(isinstance(r, Recorded) for r in replay.references)
    data = np.genfromtxt(EXAMPLES / "arm2_recorded.csv", delimiter=",", names=True)
    t = np.arange(10001) / 1000.0
    np.testing.assert_allclose(data["t"], t, rtol=0, atol=5e-13)
    np.testing.assert_allclose(data["q_joint1"], 0.4 * np.sin(0.8 * t) + 0.1 * np.sin(2.3 * t),
                               rtol=0, atol=5e-10)
    np.testing.assert_allclose(data["q_joint2"],
                               0.3 * (1 - np.cos(1.1 * t)) + 0.1 * np.sin(1.7 * t),
                               rtol=0, atol=5e-10)
    ts = np.linspace(0, 10, 1001)
    q, dq, _ = replay.sample(ts)
    np.testing.assert_allclose(dq[:, 0], 0.32 * np.cos(0.8 * ts) + 0.23 * np.cos(2.3 * ts),
                               atol=1e-5)
    assert recorded.cases["replay-one"].step_links == [1]


def test_cases_of_every_kind_survive_pickling(arm2):
    """A study may send its cases to other processes (Dask): the splines travel with them."""
    t = np.linspace(0, 10, 101)
    for name in ("arm2_points.toml", "arm2_recorded.toml"):
        for case in load_scenarios(EXAMPLES / name, arm2).cases.values():
            for a, b in zip(case.sample(t), pickle.loads(pickle.dumps(case)).sample(t)):
                np.testing.assert_array_equal(a, b)


def test_an_npz_recording_reads_like_the_csv(tmp_path, arm2):
    data = np.genfromtxt(EXAMPLES / "arm2_recorded.csv", delimiter=",", names=True)
    with open(tmp_path / "r.npz", "wb") as f:
        write_npz(f, {"t": data["t"], "q": np.column_stack([data["q_joint1"], data["q_joint2"]])})
    (tmp_path / "r.csv").write_bytes((EXAMPLES / "arm2_recorded.csv").read_bytes())
    text = ('duration = 10.0\n[[case]]\nname = "a"\n[case.defaults]\nkind = "recorded"\n'
            'file = "{}"\n')
    from_npz = load_scenarios(_write(tmp_path, text.format("r.npz"), "n.toml"), arm2)
    from_csv = load_scenarios(_write(tmp_path, text.format("r.csv"), "c.toml"), arm2)
    ts = np.linspace(0, 10, 333)
    for a, b in zip(from_npz.cases["a"].sample(ts), from_csv.cases["a"].sample(ts)):
        np.testing.assert_array_equal(a, b)


def test_the_duration_given_by_the_study_bounds_a_recording(tmp_path, arm2):
    (tmp_path / "r.csv").write_text("t,q_joint1\n" + "".join(f"{k / 10},0.1\n" for k in range(11)))
    path = _write(tmp_path, _joint1('kind = "recorded"\nfile = "r.csv"'))
    assert load_scenarios(path, arm2).cases["a"].q0 == (0.1, 0.0)
    assert load_scenarios(path, arm2, duration=1.0).cases["a"].streamed
    assert _refusal(path, arm2, duration=2.0) == (
        f"{path}: case[1].joints.joint1.file: the recording r.csv ends at t = 1 s, before the "
        "duration 2 s")


# -- what a file is refused for -------------------------------------------------------------

REFUSALS = {
    "unknown top key": ("durations = 1.0\n" + BASE,
                        "durations: unknown key; a scenario file takes duration, dt, case"),
    "unknown case key": (BASE.replace('name = "a"', 'name = "a"\nfoo = 1'),
                         "case[1].foo: unknown key; a case takes name, description, joints, "
                         "defaults"),
    "unknown joint key": (_joint1('kind = "step"\ntarget = 0.5\namplitude = 1.0'),
                          "case[1].joints.joint1.amplitude: unknown key for kind 'step'; it "
                          "takes kind, start, target"),
    "unknown kind": (_joint1('kind = "ramp"'),
                     "case[1].joints.joint1.kind: unknown kind 'ramp'; choose from step, sine, "
                     "hold, points, recorded"),
    "no kind": (_joint1("start = 0.0"),
                "case[1].joints.joint1.kind: missing; choose from step, sine, hold, points, "
                "recorded"),
    "missing joint": ('[[case]]\nname = "a"\n[case.joints.joint1]\nkind = "hold"\n',
                      "case[1].joints: joint joint2 (2) is missing; give [case.joints.joint2] "
                      "or [case.defaults]"),
    "unknown joint": (BASE + '[case.joints.wrist]\nkind = "hold"\n',
                      "case[1].joints.wrist: unknown joint; the model's joints are joint1, "
                      "joint2 (or 1..2)"),
    "index beyond the joints": (BASE + '[case.joints.3]\nkind = "hold"\n',
                                "case[1].joints.3: unknown joint; the model's joints are "
                                "joint1, joint2 (or 1..2)"),
    "a joint twice": (BASE + '[case.joints.1]\nkind = "hold"\n',
                      "case[1].joints.1: joint joint1 is given twice (as 'joint1' and '1')"),
    "string for a number": (_joint1('kind = "step"\ntarget = "0.5"'),
                            "case[1].joints.joint1.target: '0.5' is a string; give a number"),
    "boolean for a number": (_joint1('kind = "step"\ntarget = true'),
                             "case[1].joints.joint1.target: True is a boolean; give a number"),
    "inf": (_joint1('kind = "step"\ntarget = inf'),
            "case[1].joints.joint1.target: inf must be finite and at most 1e+15 in magnitude"),
    "nan": (_joint1('kind = "sine"\namplitude = nan'),
            "case[1].joints.joint1.amplitude: nan must be finite and at most 1e+15 in "
            "magnitude"),
    "huge integer": (_joint1('kind = "step"\ntarget = 100000000000000000000000'),
                     "case[1].joints.joint1.target: 100000000000000000000000 is beyond 1e+15 in "
                     "magnitude"),
    "times not increasing": (_joint1('kind = "points"\ntimes = [0, 2, 1]\n'
                                     'positions = [0, 0.1, 0.2]'),
                             "case[1].joints.joint1.times: times[2] = 1.0 s comes before "
                             "times[1] = 2.0 s; the times must increase strictly"),
    "duplicate times": (_joint1('kind = "points"\ntimes = [0, 1, 1]\npositions = [0, 0.1, 0.2]'),
                        "case[1].joints.joint1.times: times[2] = 1.0 s repeats times[1] = 1.0 "
                        "s; the times must increase strictly"),
    "negative time": (_joint1('kind = "points"\ntimes = [-1, 1]\npositions = [0, 0.1]'),
                      "case[1].joints.joint1.times: times[0] = -1.0 s; via-point times are >= 0"),
    "one via point": (_joint1('kind = "points"\ntimes = [1]\npositions = [0]'),
                      "case[1].joints.joint1.times: 1 via point(s); give at least 2"),
    "lengths differ": (_joint1('kind = "points"\ntimes = [0, 1, 2]\npositions = [0, 0.1]'),
                       "case[1].joints.joint1.positions: 2 positions for 3 times; give one "
                       "position per time"),
    "times not an array": (_joint1('kind = "points"\ntimes = "0, 1"\npositions = [0, 0.1]'),
                           "case[1].joints.joint1.times: '0, 1' is a string; give an array of "
                           "numbers"),
    "a time not a number": (_joint1('kind = "points"\ntimes = [0, "1"]\npositions = [0, 0.1]'),
                            "case[1].joints.joint1.times[1]: '1' is a string; give a number"),
    "unknown shape": (_joint1('kind = "points"\ntimes = [0, 1]\npositions = [0, 0.1]\n'
                              'shape = "cubic"'),
                      "case[1].joints.joint1.shape: unknown shape 'cubic'; choose from "
                      "minimum-jerk, quintic"),
    "missing positions": (_joint1('kind = "points"\ntimes = [0, 1]'),
                          "case[1].joints.joint1.positions: missing; kind 'points' needs times, "
                          "positions"),
    "zero frequency": (_joint1('kind = "sine"\namplitude = 0.1\nfrequency = 0'),
                       "case[1].joints.joint1.frequency: 0.0 rad/s must be > 0"),
    "joint not a table": ('[[case]]\nname = "a"\njoints = {joint1 = 1}\n',
                          "case[1].joints.joint1: 1 is an integer; give a table"),
    "duplicate case name": (BASE + BASE,
                            "case[2].name: 'a' names an earlier case too; give each case its "
                            "own name"),
    "bad case name": (BASE.replace('"a"', '"a b"'),
                      "case[1].name: 'a b': use letters, digits, _ and - only"),
    "no name": (BASE.replace('name = "a"\n', ""), "case[1].name: missing; every case has a name"),
    "no case": ("duration = 1.0\n", "case: no [[case]]; give at least one"),
    "case not a table array": ("case = 1\n", "case: must be an array of tables, [[case]]"),
    "negative duration": ("duration = -1\n" + BASE, "duration: -1.0 s must be > 0"),
    "dt beyond the duration": ("duration = 1\ndt = 2\n" + BASE,
                               "dt: 2.0 s is longer than the duration 1.0 s"),
    "dt not dividing the duration": ("duration = 1\ndt = 0.3\n" + BASE,
                                     "dt: 0.3 s does not divide the duration 1.0 s into whole "
                                     "steps"),
    "not a recording file": (_joint1('kind = "recorded"\nfile = "r.txt"'),
                             "case[1].joints.joint1.file: 'r.txt': a recording is a .csv or an "
                             ".npz file"),
    "a column of an npz": (_joint1('kind = "recorded"\nfile = "r.npz"\ncolumn = "q"'),
                           "case[1].joints.joint1.column: an .npz recording has no columns: its "
                           "array q holds the joints in the model's order"),
}


@pytest.mark.parametrize("text, reason", REFUSALS.values(), ids=REFUSALS.keys())
def test_a_bad_file_is_refused_with_one_line_naming_the_key(tmp_path, arm2, text, reason):
    path = _write(tmp_path, text)
    assert _refusal(path, arm2) == f"{path}: {reason}"


def test_not_toml_and_no_file_are_refused(tmp_path, arm2):
    path = _write(tmp_path, "[[case]\n")
    assert _refusal(path, arm2).startswith(f"{path}: not a valid TOML file (")
    missing = tmp_path / "none.toml"
    assert _refusal(missing, arm2) == (f"{missing}: cannot read the scenario file (No such file "
                                       "or directory)")
    path = _write(tmp_path, _joint1('kind = "recorded"\nfile = "none.csv"'))
    assert _refusal(path, arm2) == (f"{tmp_path / 'none.csv'}: cannot read the recording (No "
                                    "such file or directory)")


GOOD_ROWS = "t,q_joint1\n0,0\n0.1,0.01\n0.2,0.02\n0.3,0.03\n"
CSV_REFUSALS = {
    "a gap": (GOOD_ROWS.replace("0.1,0.01", "0.1,"),
              "line 3: column 'q_joint1' is empty (a gap); give a number in every row"),
    "a gap in t": (GOOD_ROWS.replace("0.2,0.02", " ,0.02"),
                   "line 4: column 't' is empty (a gap); give a number in every row"),
    "nan": (GOOD_ROWS.replace("0.01", "nan"),
            "line 3: column 'q_joint1' is 'nan'; every value must be finite (no NaN or inf)"),
    "inf": (GOOD_ROWS.replace("0.01", "-inf"),
            "line 3: column 'q_joint1' is '-inf'; every value must be finite (no NaN or inf)"),
    "not a number": (GOOD_ROWS.replace("0.02", "abc"),
                     "line 4: column 'q_joint1' holds 'abc', not a number"),
    "t not increasing": (GOOD_ROWS.replace("0.2,", "0.1,"),
                         "line 4: t = 0.1 s does not increase (the row before has t = 0.1 s)"),
    "too few rows": ("t,q_joint1\n0,0\n0.2,0.1\n0.3,0.2\n",
                     "line 4: 3 rows of samples; a recording needs at least 4"),
    "missing column": (GOOD_ROWS.replace("q_joint1", "q1"),
                       "line 1: no column 'q_joint1'; the columns found: t, q1"),
    "a field too many": (GOOD_ROWS.replace("0.2,0.02", "0.2,0.02,7"),
                         "line 4: 3 fields, but the header names 2 columns"),
    "no header": ("\n\n", "line 1: no header row; the first line names the columns, e.g. "
                          "t,q_joint1"),
}


@pytest.mark.parametrize("rows, reason", CSV_REFUSALS.values(), ids=CSV_REFUSALS.keys())
def test_a_bad_csv_is_refused_with_its_line(tmp_path, arm2, rows, reason):
    (tmp_path / "r.csv").write_text(rows)
    path = _write(tmp_path, _joint1('kind = "recorded"\nfile = "r.csv"'))
    assert _refusal(path, arm2) == f"{tmp_path / 'r.csv'}, {reason}"


def test_a_good_csv_with_blank_lines_and_a_bom_reads(tmp_path, arm2):
    (tmp_path / "r.csv").write_bytes(b"\xef\xbb\xbf" + GOOD_ROWS.replace("\n0.2", "\n\n0.2")
                                     .encode() + b"\n\n")
    path = _write(tmp_path, 'duration = 0.3\n' + _joint1('kind = "recorded"\nfile = "r.csv"'))
    ref = load_scenarios(path, arm2).cases["a"].references[0]
    np.testing.assert_array_equal(ref.t, [0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(ref.sample(np.array([0.15]))[1], [0.1], rtol=1e-12)


def test_a_recording_must_cover_the_duration(tmp_path, arm2):
    (tmp_path / "r.csv").write_text(GOOD_ROWS)
    path = _write(tmp_path, "duration = 10\n" + _joint1('kind = "recorded"\nfile = "r.csv"'))
    assert _refusal(path, arm2) == (f"{path}: case[1].joints.joint1.file: the recording r.csv "
                                    "ends at t = 0.3 s, before the duration 10 s")
    (tmp_path / "r.csv").write_text(GOOD_ROWS.replace("0,0\n", "0.05,0\n", 1))
    path = _write(tmp_path, _joint1('kind = "recorded"\nfile = "r.csv"'))
    assert _refusal(path, arm2) == (f"{path}: case[1].joints.joint1.file: the recording r.csv "
                                    "starts at t = 0.05 s; it must cover t = 0")


@pytest.mark.parametrize("arrays, reason", [
    ({"t": np.arange(5.0)}, "no array 'q'; a recording holds arrays t (N,) and q (N, 2)"),
    ({"t": np.arange(5.0), "q": np.zeros((5, 3))},
     "array t has shape (5,) and q (5, 3); give t (N,) and q (N, 2), the joints in the model's "
     "order"),
    ({"t": np.arange(5.0), "q": np.array([[0, 0]] * 4 + [[0, np.nan]])},
     "array q holds NaN or inf (row 4); every value must be finite"),
    ({"t": np.array([0, 1, 3, 2, 4.0]), "q": np.zeros((5, 2))},
     "t[3] = 2.0 s does not increase (t[2] = 3.0 s)"),
    ({"t": np.arange(3.0), "q": np.zeros((3, 2))}, "3 samples; a recording needs at least 4"),
])
def test_a_bad_npz_is_refused(tmp_path, arm2, arrays, reason):
    with open(tmp_path / "r.npz", "wb") as f:
        write_npz(f, arrays)
    path = _write(tmp_path, _joint1('kind = "recorded"\nfile = "r.npz"'))
    assert _refusal(path, arm2) == f"{tmp_path / 'r.npz'}: {reason}"


def test_a_pickled_npz_is_refused_without_loading_it(tmp_path, arm2):
    np.savez(tmp_path / "r.npz", t=np.arange(5.0), q=np.array([None] * 5, dtype=object))
    path = _write(tmp_path, _joint1('kind = "recorded"\nfile = "r.npz"'))
    message = _refusal(path, arm2)
    assert message.startswith(f"{tmp_path / 'r.npz'}: ")
    assert "pickle" in message or "object" in message


# -- the limits ------------------------------------------------------------------------------

def test_a_start_outside_the_position_limits_is_refused(tmp_path, arm2):
    model = _limited(arm2, [-1, -1], [1, 1], [2, 2])
    path = _write(tmp_path, _joint1('kind = "step"\nstart = -1.2\ntarget = 0.0'))
    assert _refusal(path, model) == (f"{path}: case[1].joints.joint1.start: case 'a', joint "
                                     "joint1: the start -1.2 rad is outside the position limits "
                                     "[-1, 1] rad")


def test_a_step_beyond_a_limit_is_refused_at_once(tmp_path, arm2):
    model = _limited(arm2, [-1, -1], [1, 1], [2, 2])
    path = _write(tmp_path, '[[case]]\nname = "a"\n[case.defaults]\nkind = "step"\nstart = 0.0\n'
                            'target = 1.5\n')
    assert _refusal(path, model) == (f"{path}: case[1].defaults: case 'a', joint joint1: q_r = "
                                     "1.5 rad at t = 0.000 s is outside the position limits "
                                     "[-1, 1] rad")
    assert load_scenarios(path, arm2).cases["a"].step_links == [0, 1]  # no limits, no refusal


def test_a_move_that_leaves_the_range_is_refused_at_the_first_ms_outside(tmp_path, arm2):
    """0 -> 1.5 rad in 2 s, minimum-jerk, against q <= 1: it crosses where
    1.5 (10 s^3 - 15 s^4 + 6 s^5) = 1, t = 2 s; the first 1 kHz sample beyond is named."""
    model = _limited(arm2, [-1, -1], [1, 1], [2, 2])
    path = _write(tmp_path, "duration = 3\n" + _joint1('kind = "points"\ntimes = [0, 2]\n'
                                                       'positions = [0, 1.5]'))
    s = brentq(lambda s: 1.5 * (10 * s**3 - 15 * s**4 + 6 * s**5) - 1, 0, 1, xtol=1e-14)
    first = math.ceil(2 * s * 1000) / 1000
    q = ViaPoints((0, 2), (0, 1.5)).evaluate(np.array([first]))[0]
    assert _refusal(path, model) == (f"{path}: case[1].joints.joint1: case 'a', joint joint1: "
                                     f"q_r = {q:.6g} rad at t = {first:.3f} s is outside the "
                                     "position limits [-1, 1] rad")


def test_a_move_faster_than_the_velocity_limit_is_refused(tmp_path, arm2):
    """0 -> 0.9 rad in 0.5 s peaks at 1.875 x 0.9 / 0.5 = 3.375 rad/s, above 2."""
    model = _limited(arm2, [-1, -1], [1, 1], [2, 2])
    path = _write(tmp_path, _joint1('kind = "points"\ntimes = [0, 0.5]\npositions = [0, 0.9]'))
    s = brentq(lambda s: 0.9 / 0.5 * 30 * s**2 * (1 - s) ** 2 - 2, 0, 0.5, xtol=1e-14)
    first = math.ceil(0.5 * s * 1000) / 1000
    dq = ViaPoints((0, 0.5), (0, 0.9)).sample(np.array([first]))[1][0]
    assert _refusal(path, model) == (f"{path}: case[1].joints.joint1: case 'a', joint joint1: "
                                     f"|dq_r| = {dq:.6g} rad/s at t = {first:.3f} s is above the "
                                     "velocity limit 2 rad/s")
    assert 3.375 == pytest.approx(1.875 * 0.9 / 0.5)


def test_a_sine_is_checked_over_a_period_without_a_duration_and_at_its_peaks(tmp_path, arm2):
    """0.9 + 0.2 sin(t) passes 1 at t = pi/6: the first ms beyond is named; with a duration of
    0.5 s it stays inside. 0.9 + (0.1 + 1e-9) sin(t) leaves only at its peak t = pi/2, which no
    1 kHz sample sees (0.9 + 0.1 sin(1.571) < 1) but the check samples exactly."""
    model = _limited(arm2, [-1, -1], [1, 1], [2, 2])
    path = _write(tmp_path, _joint1('kind = "sine"\noffset = 0.9\namplitude = 0.2'))
    first = math.ceil(1000 * math.pi / 6) / 1000
    assert _refusal(path, model) == (f"{path}: case[1].joints.joint1: case 'a', joint joint1: "
                                     f"q_r = {0.9 + 0.2 * math.sin(first):.6g} rad at t = "
                                     f"{first:.3f} s is outside the position limits [-1, 1] rad")
    assert load_scenarios(path, model, duration=0.5).cases["a"].q0 == (0.9, 0.0)
    peak = _write(tmp_path, _joint1('kind = "sine"\noffset = 0.9\namplitude = 0.100000001'),
                  "p.toml")
    assert 0.9 + 0.100000001 * max(np.sin(np.arange(7000) / 1000)) < 1
    assert _refusal(peak, model) == (f"{peak}: case[1].joints.joint1: case 'a', joint joint1: "
                                     "q_r = 1 rad at t = 1.571 s is outside the position "
                                     "limits [-1, 1] rad")
    fast = _write(tmp_path, _joint1('kind = "sine"\namplitude = 0.5\nfrequency = 5'), "f.toml")
    assert _refusal(fast, model) == (f"{fast}: case[1].joints.joint1: case 'a', joint joint1: "
                                     "|dq_r| = 2.5 rad/s at t = 0.000 s is above the velocity "
                                     "limit 2 rad/s")


def test_a_recording_beyond_a_limit_is_refused(tmp_path, arm2):
    model = _limited(arm2, [-1, -1], [1, 1], [20, 20])
    (tmp_path / "r.csv").write_text("t,q_joint1\n" + "".join(f"{k / 100},{k / 50}\n"
                                                            for k in range(101)))
    path = _write(tmp_path, _joint1('kind = "recorded"\nfile = "r.csv"'))
    assert _refusal(path, model) == (f"{path}: case[1].joints.joint1: case 'a', joint joint1: "
                                     "q_r = 1.002 rad at t = 0.501 s is outside the position "
                                     "limits [-1, 1] rad")

"""Scenario files: the cases of a study read from TOML, checked against a model's joints
and limits before anything runs.

The format (version 1)::

    # armctl scenario, version 1
    duration = 10.0            # s (optional: the study's --duration otherwise)
    dt = 1e-4                  # s (optional: the study's --dt otherwise)

    [[case]]
    name = "lift"              # required, unique, letters, digits, _ and -
    description = "..."        # optional (generated from the references otherwise)

    [case.joints.shoulder]     # the model's joint name, or its 1-based index "1".."n"
    start = 0.1                # optional, rad (m); the run starts at rest there
    kind = "step"              # then: target
    # kind = "sine"            #   amplitude; offset (0), frequency (1, rad/s), phase (0, rad)
    # kind = "hold"            #   (no more keys) stays at its start
    # kind = "points"          #   times (s), positions, shape ("minimum-jerk" or "quintic")
    # kind = "recorded"        #   file (.csv or .npz), column (CSV only, "q_<joint name>")

    [case.defaults]            # optional: the reference of every joint not listed
    kind = "hold"

Every joint of the model appears in every case, under ``[case.joints.<joint>]`` or through
``[case.defaults]`` (which applies, whole, to the joints not listed). A joint's ``start``
defaults to its reference at ``t = 0``; a ``hold`` without a start holds the design pose
(:func:`~sim.core.scenarios.design_pose`: the centre of the joint's range, 0 without one).

- ``step`` is ``q_r = target`` from ``t = 0``; ``sine`` is
  ``q_r = offset + amplitude sin(frequency t + phase)``, frequency in rad/s. Both become a
  :class:`~sim.core.scenarios.LinkReference`, exactly what the paper's cases hold.
- ``points`` becomes :class:`~sim.core.references.ViaPoints` (``shape`` defaults to
  ``"minimum-jerk"``); ``recorded`` becomes :class:`~sim.core.references.Recorded`.
- A recording is a CSV (a header row naming the columns; ``t`` in s and the joint's column,
  ``q_<joint name>`` unless ``column`` says otherwise; blank lines are skipped) or an NPZ
  of plain arrays ``t`` (N,) and ``q`` (N, n), joints in the model's order, read through
  :func:`armctl.base.npz.read_npz` (no pickles). Its path is relative to the TOML file's
  folder (an absolute path is taken as it is); it is the only other file read. Each file is at most :data:`MAX_BYTES` bytes
  (the NPZ's arrays likewise, uncompressed). It must cover ``[0, duration]``.

Checked before any simulation, each failure raising :class:`ScenarioFileError` with one line
``"<file>: <key path as written>: <reason>"`` (``"<csv file>, line <N>: <reason>"`` for a
CSV; ``case[1]`` is the first ``[[case]]``): a ``dt`` that does not divide the
``duration`` into whole steps, unknown keys (the allowed ones listed), unknown
kinds, missing or unknown joints, wrong types, numbers that are not finite or are beyond
:data:`MAX_MAGNITUDE`, via-point times that do not increase, lengths that differ, a CSV with
an empty field, NaN, a non-number, ``t`` not increasing, fewer than four rows or a missing
column, a recording shorter than the duration, and the limits: every reference is sampled
at :data:`CHECK_RATE` (1 kHz) over ``[0, duration]``, plus its via points, the middle of
every minimum-jerk segment (where its rate peaks) and a sine's peaks, and a position outside
the model's ``limits.lower/upper`` or a rate above ``limits.velocity`` is refused with the
case, the joint, the time (to the ms) and the limit; so is a start outside the position
limits. Without a duration (none in the file, none given), each reference is checked over
the span that holds all its values: a sine's period, up to the last via point, the
recording. A window longer than ``MAX_CHECK_SAMPLES / CHECK_RATE`` is sampled at
:data:`MAX_CHECK_SAMPLES` even times instead.
"""
from __future__ import annotations

import csv
import io
import math
import re
import tomllib
from array import array
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armctl.base.npz import NpzError, read_npz
from sim.core.checks import whole_multiple
from sim.core.references import MIN_RECORDED, SHAPES, TIME_SLACK, Recorded, ViaPoints
from sim.core.scenarios import LinkReference, Scenario, design_pose

__all__ = ["ScenarioFile", "ScenarioFileError", "load_scenarios", "KINDS", "MAX_BYTES",
           "MAX_MAGNITUDE", "CHECK_RATE", "MAX_CHECK_SAMPLES"]

#: Keys of a joint's table by kind, besides ``kind`` and ``start``; the first are required.
KINDS = {"step": (("target",), ()),
         "sine": (("amplitude",), ("offset", "frequency", "phase")),
         "hold": ((), ()),
         "points": (("times", "positions"), ("shape",)),
         "recorded": (("file",), ("column",))}
TOP_KEYS = ("duration", "dt", "case")
CASE_KEYS = ("name", "description", "joints", "defaults")
#: The largest scenario, CSV or NPZ file (bytes) read.
MAX_BYTES = 64 << 20
#: The largest magnitude a number may have (TOML integers are unbounded).
MAX_MAGNITUDE = 1e15
#: Rate (Hz) at which the limits are checked, and the most samples a window takes.
CHECK_RATE = 1000.0
MAX_CHECK_SAMPLES = 1_000_000
_NAME = re.compile(r"[A-Za-z0-9_-]+")


class ScenarioFileError(ValueError):
    """A scenario file (or a recording it names) that cannot be used; one line."""


@dataclass(frozen=True)
class ScenarioFile:
    """A read scenario file: its cases, in file order, and the duration and step it states
    (None where it states none: the study's own apply)."""

    path: Path
    duration: float | None
    dt: float | None
    cases: dict[str, Scenario]


def load_scenarios(path, model, duration: float | None = None) -> ScenarioFile:
    """Read and check the scenario file ``path`` for ``model`` (module docstring).

    Parameters
    ----------
    duration : float, optional
        The horizon (s) to check the references against when the file states none (the
        study's ``--duration``).

    Raises
    ------
    ScenarioFileError
        One line naming the file and the key (or the CSV line) and the reason.
    """
    path = Path(path)
    data = _parse(path)
    unknown = [k for k in data if k not in TOP_KEYS]
    if unknown:
        _fail(path, unknown[0], f"unknown key; a scenario file takes {', '.join(TOP_KEYS)}")
    own = {k: _positive(path, k, data[k]) for k in ("duration", "dt") if k in data}
    if "dt" in own and "duration" in own:
        if own["dt"] > own["duration"]:
            _fail(path, "dt", f"{own['dt']!r} s is longer than the duration "
                              f"{own['duration']!r} s")
        if whole_multiple(own["duration"], own["dt"]) is None:
            _fail(path, "dt", f"{own['dt']!r} s does not divide the duration "
                              f"{own['duration']!r} s into whole steps")
    horizon = own.get("duration", duration)
    cases = data.get("case")
    if cases is None:
        _fail(path, "case", "no [[case]]; give at least one")
    if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
        _fail(path, "case", "must be an array of tables, [[case]]")
    reader = _Reader(path, model, horizon)
    out: dict[str, Scenario] = {}
    for k, case in enumerate(cases, start=1):
        scenario = reader.case(f"case[{k}]", case)
        if scenario.name in out:
            _fail(path, f"case[{k}].name", f"{scenario.name!r} names an earlier case too; "
                                           "give each case its own name")
        out[scenario.name] = scenario
    return ScenarioFile(path=path, duration=own.get("duration"), dt=own.get("dt"), cases=out)


def _fail(path, key: str, reason: str):
    raise ScenarioFileError(f"{path}: {key}: {reason}")


def _bounded_bytes(path: Path, what: str) -> bytes:
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as err:
        raise ScenarioFileError(f"{path}: cannot read the {what} ({err.strerror or err})") \
            from None
    if len(data) > MAX_BYTES:
        raise ScenarioFileError(f"{path}: the {what} is larger than {MAX_BYTES} bytes, the most "
                                "read")
    return data


def _parse(path: Path) -> dict:
    data = _bounded_bytes(path, "scenario file")
    try:
        return tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as err:
        raise ScenarioFileError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})") \
            from None
    except tomllib.TOMLDecodeError as err:
        raise ScenarioFileError(f"{path}: not a valid TOML file ({err})") from None


def _type_name(value) -> str:
    return {bool: "a boolean", str: "a string", list: "an array", dict: "a table",
            int: "an integer", float: "a float"}.get(type(value), type(value).__name__)


def _number(path, key: str, value) -> float:
    """A finite float from a TOML int or float of magnitude at most MAX_MAGNITUDE."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(path, key, f"{value!r} is {_type_name(value)}; give a number")
    if isinstance(value, int) and abs(value) > MAX_MAGNITUDE:
        _fail(path, key, f"{value} is beyond {MAX_MAGNITUDE:g} in magnitude")
    value = float(value)
    if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
        _fail(path, key, f"{value!r} must be finite and at most {MAX_MAGNITUDE:g} in magnitude")
    return value


def _positive(path, key: str, value) -> float:
    value = _number(path, key, value)
    if value <= 0:
        _fail(path, key, f"{value!r} s must be > 0")
    return value


def _numbers(path, key: str, value) -> tuple[float, ...]:
    if not isinstance(value, list):
        _fail(path, key, f"{value!r} is {_type_name(value)}; give an array of numbers")
    return tuple(_number(path, f"{key}[{i}]", v) for i, v in enumerate(value))


def _string(path, key: str, value) -> str:
    if not isinstance(value, str):
        _fail(path, key, f"{value!r} is {_type_name(value)}; give a string")
    return value


def _table(path, key: str, value) -> dict:
    if not isinstance(value, dict):
        _fail(path, key, f"{value!r} is {_type_name(value)}; give a table")
    return value


class _Reader:
    """Builds the cases of one file for one model; reads each recording once."""

    def __init__(self, path: Path, model, horizon: float | None):
        self.path, self.model, self.horizon = path, model, horizon
        self.names = list(model.joint_names)
        self.limits = model.limits
        self.units = list(self.limits.units.get("position", ["rad"] * model.n))
        self.rest = design_pose(model)
        self._recordings: dict = {}

    def fail(self, key, reason):
        _fail(self.path, key, reason)

    def _joint_index(self, where: str, key: str) -> int:
        if key in self.names:
            return self.names.index(key)
        if key.isdigit() and 1 <= int(key) <= len(self.names):
            return int(key) - 1
        self.fail(f"{where}.{key}", f"unknown joint; the model's joints are "
                                    f"{', '.join(self.names)} (or 1..{len(self.names)})")

    def case(self, where: str, case: dict) -> Scenario:
        unknown = [k for k in case if k not in CASE_KEYS]
        if unknown:
            self.fail(f"{where}.{unknown[0]}", f"unknown key; a case takes {', '.join(CASE_KEYS)}")
        if "name" not in case:
            self.fail(f"{where}.name", "missing; every case has a name")
        name = _string(self.path, f"{where}.name", case["name"])
        if not _NAME.fullmatch(name):
            self.fail(f"{where}.name", f"{name!r}: use letters, digits, _ and - only")
        joints = _table(self.path, f"{where}.joints", case.get("joints", {}))
        defaults = case.get("defaults")
        if defaults is not None:
            _table(self.path, f"{where}.defaults", defaults)
        given: dict[int, tuple[str, dict]] = {}
        for key, spec in joints.items():
            i = self._joint_index(f"{where}.joints", key)
            if i in given:
                self.fail(f"{where}.joints.{key}", f"joint {self.names[i]} is given twice (as "
                                                   f"{given[i][0]!r} and {key!r})")
            given[i] = (key, spec)
        refs, starts, summary = [], [], []
        for i, joint in enumerate(self.names):
            if i in given:
                key, spec = f"{where}.joints.{given[i][0]}", given[i][1]
            elif defaults is not None:
                key, spec = f"{where}.defaults", defaults
            else:
                self.fail(f"{where}.joints", f"joint {joint} ({i + 1}) is missing; give "
                                             f"[case.joints.{joint}] or [case.defaults]")
            ref, start, text = self.joint(key, _table(self.path, key, spec), i)
            refs.append(ref)
            starts.append(start)
            summary.append(f"{joint}: {text}")
        if "description" in case:
            description = _string(self.path, f"{where}.description", case["description"])
        else:
            description = "; ".join(summary)
        scenario = Scenario(name=name, description=description, references=tuple(refs),
                            q0=tuple(starts))
        self.check_limits(where, given, scenario)
        return scenario

    def joint(self, key: str, spec: dict, i: int):
        """``(reference, start, summary)`` of joint ``i`` from its table at ``key``."""
        if "kind" not in spec:
            self.fail(f"{key}.kind", f"missing; choose from {', '.join(KINDS)}")
        kind = _string(self.path, f"{key}.kind", spec["kind"])
        if kind not in KINDS:
            self.fail(f"{key}.kind", f"unknown kind {kind!r}; choose from {', '.join(KINDS)}")
        required, optional = KINDS[kind]
        allowed = ("kind", "start", *required, *optional)
        for k in spec:
            if k not in allowed:
                self.fail(f"{key}.{k}", f"unknown key for kind {kind!r}; it takes "
                                        f"{', '.join(allowed)}")
        for k in required:
            if k not in spec:
                self.fail(f"{key}.{k}", f"missing; kind {kind!r} needs {', '.join(required)}")
        start = _number(self.path, f"{key}.start", spec["start"]) if "start" in spec else None
        unit = self.units[i]

        def num(k: str, default: float) -> float:
            return _number(self.path, f"{key}.{k}", spec[k]) if k in spec else default

        if kind == "step":
            ref = LinkReference(offset=num("target", 0.0))
            text = f"step to {ref.offset:g} {unit}"
        elif kind == "sine":
            omega = num("frequency", 1.0)
            if omega <= 0:
                self.fail(f"{key}.frequency", f"{omega!r} rad/s must be > 0")
            ref = LinkReference(offset=num("offset", 0.0), amplitude=num("amplitude", 0.0),
                                omega=omega, phase=num("phase", 0.0))
            text = (f"{ref.offset:g} + {ref.amplitude:g} sin({ref.omega:g} t + {ref.phase:g}) "
                    f"{unit}")
        elif kind == "hold":
            start = float(self.rest[i]) if start is None else start
            ref = LinkReference(offset=start)
            text = f"holds {start:g} {unit}"
        elif kind == "points":
            ref = self.points(key, spec)
            text = f"{ref.shape} through {len(ref.times)} points"
        else:
            ref, name = self.recorded(key, spec, i)
            text = f"recorded ({name})"
        if start is None:
            start = float(ref.sample(np.zeros(1))[0][0])
        return ref, start, text

    def points(self, key: str, spec: dict) -> ViaPoints:
        times = _numbers(self.path, f"{key}.times", spec["times"])
        positions = _numbers(self.path, f"{key}.positions", spec["positions"])
        shape = _string(self.path, f"{key}.shape", spec.get("shape", SHAPES[0]))
        if shape not in SHAPES:
            self.fail(f"{key}.shape", f"unknown shape {shape!r}; choose from {', '.join(SHAPES)}")
        if len(times) < 2:
            self.fail(f"{key}.times", f"{len(times)} via point(s); give at least 2")
        if len(positions) != len(times):
            self.fail(f"{key}.positions", f"{len(positions)} positions for {len(times)} times; "
                                          "give one position per time")
        if times[0] < 0:
            self.fail(f"{key}.times", f"times[0] = {times[0]!r} s; via-point times are >= 0")
        for k in range(1, len(times)):
            if times[k] <= times[k - 1]:
                what = "repeats" if times[k] == times[k - 1] else "comes before"
                self.fail(f"{key}.times", f"times[{k}] = {times[k]!r} s {what} times[{k - 1}] = "
                                          f"{times[k - 1]!r} s; the times must increase strictly")
        return ViaPoints(times=times, positions=positions, shape=shape)

    def recorded(self, key: str, spec: dict, i: int) -> tuple[Recorded, str]:
        name = _string(self.path, f"{key}.file", spec["file"])
        file = self.path.parent / name
        suffix = file.suffix.lower()
        if suffix not in (".csv", ".npz"):
            self.fail(f"{key}.file", f"{name!r}: a recording is a .csv or an .npz file")
        if suffix == ".npz" and "column" in spec:
            self.fail(f"{key}.column", "an .npz recording has no columns: its array q holds "
                                       "the joints in the model's order")
        column = _string(self.path, f"{key}.column",
                         spec.get("column", f"q_{self.names[i]}"))
        if suffix == ".csv":
            t, q = self._csv(file, column)
        else:
            t, q = self._npz(file, i)
        ref = Recorded(t, q)
        t0, t1 = ref.span
        if t0 > TIME_SLACK:
            self.fail(f"{key}.file", f"the recording {name} starts at t = {t0:g} s; it must "
                                     "cover t = 0")
        if self.horizon is not None and t1 < self.horizon - TIME_SLACK * (1 + self.horizon):
            self.fail(f"{key}.file", f"the recording {name} ends at t = {t1:g} s, before the "
                                     f"duration {self.horizon:g} s")
        return ref, name

    def _csv(self, file: Path, column: str):
        cache = ("csv", file, column)
        if cache not in self._recordings:
            if ("text", file) not in self._recordings:
                raw = _bounded_bytes(file, "recording")
                try:
                    self._recordings[("text", file)] = raw.decode("utf-8-sig")
                except UnicodeDecodeError as err:
                    line = raw[:err.start].count(b"\n") + 1
                    raise ScenarioFileError(f"{file}, line {line}: not UTF-8 text") from None
            self._recordings[cache] = _csv_columns(file, self._recordings[("text", file)],
                                                   column)
        return self._recordings[cache]

    def _npz(self, file: Path, i: int):
        if ("npz", file) not in self._recordings:
            self._recordings[("npz", file)] = _npz_arrays(file, self.model.n)
        t, q = self._recordings[("npz", file)]
        return t, q[:, i]

    def check_limits(self, where: str, given: dict, scenario: Scenario) -> None:
        """Refuse a start outside the position limits and a reference outside them or
        faster than the velocity limit (module docstring)."""
        lower, upper = self.limits.lower, self.limits.upper
        velocity = self.limits.velocity
        for i, (ref, start) in enumerate(zip(scenario.references, scenario.q0)):
            joint, unit = self.names[i], self.units[i]
            key = f"{where}.joints.{given[i][0]}" if i in given else f"{where}.defaults"
            bounds = f"[{lower[i]:g}, {upper[i]:g}] {unit}"
            if not lower[i] <= start <= upper[i]:
                self.fail(f"{key}.start" if i in given and "start" in given[i][1] else key,
                          f"case {scenario.name!r}, joint {joint}: the start {start:g} {unit} "
                          f"is outside the position limits {bounds}")
            t = _limit_times(ref, self.horizon)
            q, dq, _ = ref.sample(t)
            outside = (q < lower[i]) | (q > upper[i])
            fast = np.abs(dq) > velocity[i]
            if outside.any() or fast.any():
                k_pos = int(np.argmax(outside)) if outside.any() else len(t)
                k_vel = int(np.argmax(fast)) if fast.any() else len(t)
                if k_pos <= k_vel:
                    self.fail(key, f"case {scenario.name!r}, joint {joint}: q_r = {q[k_pos]:.6g} "
                                   f"{unit} at t = {t[k_pos]:.3f} s is outside the position "
                                   f"limits {bounds}")
                self.fail(key, f"case {scenario.name!r}, joint {joint}: |dq_r| = "
                               f"{abs(dq[k_vel]):.6g} {unit}/s at t = {t[k_vel]:.3f} s is above "
                               f"the velocity limit {velocity[i]:g} {unit}/s")


def _limit_times(ref, horizon: float | None) -> np.ndarray:
    """The sorted times (s) at which ``ref`` is checked against the limits."""
    extra: list = [0.0]
    if isinstance(ref, LinkReference):
        if ref.is_step:
            return np.zeros(1)
        period = 2 * math.pi / ref.omega
        window = period if horizon is None else min(horizon, period)
        # the peaks of q (w t + phi = pi/2 + k pi) and of dq (w t + phi = k pi)
        first = (-ref.phase) % (math.pi / 2) / ref.omega
        extra += list(np.arange(first, window, math.pi / 2 / ref.omega))
    elif isinstance(ref, ViaPoints):
        times = np.array(ref.times)
        window = times[-1] if horizon is None else min(horizon, times[-1])
        extra += list(times) + list((times[1:] + times[:-1]) / 2)
    else:
        window = ref.span[1] if horizon is None else horizon
        extra += list(ref.t[(ref.t >= 0) & (ref.t <= window)])
    count = min(MAX_CHECK_SAMPLES, int(math.floor(window * CHECK_RATE)) + 1)
    grid = np.linspace(0.0, (count - 1) / CHECK_RATE, count) if count < MAX_CHECK_SAMPLES \
        else np.linspace(0.0, window, count)
    t = np.concatenate([grid, np.array(extra, dtype=float), [window]])
    return np.unique(t[(t >= 0) & (t <= window)])


def _csv_columns(file: Path, text: str, column: str):
    """``(t, q)`` from a CSV's ``t`` column and ``column``; every fault is named by line."""
    def fail(line, reason):
        raise ScenarioFileError(f"{file}, line {line}: {reason}")

    reader = csv.reader(io.StringIO(text))
    header, line = None, 1
    for row in reader:
        if any(f.strip() for f in row):
            header, line = [f.strip() for f in row], reader.line_num
            break
    if header is None:
        fail(line, "no header row; the first line names the columns, e.g. t,q_joint1")
    for name in ("t", column):
        if name not in header:
            fail(line, f"no column {name!r}; the columns found: {', '.join(header)}")
    it, iq = header.index("t"), header.index(column)
    t, q = array("d"), array("d")
    for row in reader:
        if not any(f.strip() for f in row):
            continue
        line = reader.line_num
        if len(row) != len(header):
            fail(line, f"{len(row)} fields, but the header names {len(header)} columns")
        for index, name, out in ((it, "t", t), (iq, column, q)):
            field = row[index].strip()
            if not field:
                fail(line, f"column {name!r} is empty (a gap); give a number in every row")
            try:
                value = float(field)
            except ValueError:
                fail(line, f"column {name!r} holds {field!r}, not a number")
            if not math.isfinite(value):
                fail(line, f"column {name!r} is {field!r}; every value must be finite "
                           "(no NaN or inf)")
            out.append(value)
        if len(t) > 1 and t[-1] <= t[-2]:
            fail(line, f"t = {t[-1]!r} s does not increase (the row before has t = {t[-2]!r} s)")
    if len(t) < MIN_RECORDED:
        fail(line, f"{len(t)} rows of samples; a recording needs at least {MIN_RECORDED}")
    return np.frombuffer(t, dtype=float).copy(), np.frombuffer(q, dtype=float).copy()


def _npz_arrays(file: Path, n: int):
    """``(t (N,), q (N, n))`` from an NPZ recording, checked."""
    def fail(reason):
        raise ScenarioFileError(f"{file}: {reason}")

    try:
        arrays = read_npz(file, max_member=MAX_BYTES, max_total=2 * MAX_BYTES,
                          names={"t", "q"})
    except NpzError as err:
        raise ScenarioFileError(str(err)) from None
    for name in ("t", "q"):
        if name not in arrays:
            fail(f"no array {name!r}; a recording holds arrays t (N,) and q (N, {n})")
        if arrays[name].dtype.kind not in "iuf":
            fail(f"array {name} holds {arrays[name].dtype}; give real numbers")
    t, q = arrays["t"].astype(float), arrays["q"].astype(float)
    if q.ndim == 1 and n == 1:
        q = q[:, None]
    if t.ndim != 1 or q.shape != (t.size, n):
        fail(f"array t has shape {t.shape} and q {q.shape}; give t (N,) and q (N, {n}), the "
             "joints in the model's order")
    for name, values in (("t", t), ("q", q)):
        if not np.all(np.isfinite(values)):
            row = int(np.nonzero(~np.isfinite(values))[0][0])
            fail(f"array {name} holds NaN or inf (row {row}); every value must be finite")
    if t.size < MIN_RECORDED:
        fail(f"{t.size} samples; a recording needs at least {MIN_RECORDED}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        fail(f"t[{k}] = {float(t[k])!r} s does not increase (t[{k - 1}] = {float(t[k - 1])!r} s)")
    return t, q

"""Every file armctl reads, fuzzed (issue #25, acceptance): hardware profiles (TOML), results
files and manifests (JSON) and saved runs (NPZ) drawn by Hypothesis are either read or
refused with the reader's own one-line error, never a traceback, an ``OverflowError`` or a
``RecursionError``.

The generators mix valid keys with hostile values: integers far beyond a float, NaN and
infinities, deep nesting, wrong types, empty and huge lists; NPZ files with missing,
mis-shaped, object, compressed and truncated members. Each example runs the reader in this
process (derandomised, 60 examples a kind).
"""
from __future__ import annotations

import io
import json
import shutil
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

FUZZ = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                suppress_health_check=list(HealthCheck))

# --- TOML -------------------------------------------------------------------------------

SECTIONS = {"actuator": ["torque_limit"], "plant": ["viscous", "coulomb"],
            "controller": ["period", "delay"], "sensor": ["encoder_counts", "rate_filter_hz"],
            "bogus": ["x"]}
SCALARS = st.one_of(
    st.integers(min_value=-10**6, max_value=10**6),
    st.sampled_from(["1" + "0" * 400, "-1" + "0" * 30, "1" + "0" * 5000, "nan", "inf", "-inf",
                     "1e400", "0", "0.0", '"model"', '"x"', "true", "1979-05-27"]),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
)


def _toml_value(depth: int):
    scalar = SCALARS.map(str)
    if depth == 0:
        return scalar
    inner = _toml_value(depth - 1)
    return st.one_of(scalar, st.lists(inner, max_size=4).map(lambda v: f"[{', '.join(v)}]"))


@st.composite
def toml_texts(draw):
    lines = []
    for section in draw(st.lists(st.sampled_from(sorted(SECTIONS)), max_size=4, unique=True)):
        lines.append(f"[{section}]")
        for key in draw(st.lists(st.sampled_from(SECTIONS[section]), max_size=3, unique=True)):
            lines.append(f"{key} = {draw(_toml_value(2))}")
    if draw(st.booleans()):
        depth = draw(st.sampled_from([3, 70, 5000]))
        lines.insert(0, f"deep = {'[' * depth}{']' * depth}")
    return "\n".join(lines) + "\n"


@FUZZ
@given(text=toml_texts())
def test_any_hardware_profile_is_read_or_refused_in_one_line(tmp_path_factory, text):
    from sim.engine.hardware import HardwareProfileError, load_profile

    path = tmp_path_factory.mktemp("toml") / "p.toml"
    path.write_text(text)
    try:
        profile = load_profile(path)
        profile.check(2, 1e-3)
        profile.check_run(0.2, 1e-3)
        profile.inputs(2, 1e-3)
    except HardwareProfileError as err:
        assert len(str(err).splitlines()) == 1, err


# --- JSON -------------------------------------------------------------------------------

LEAVES = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False),
                   st.text(max_size=8))
JSON = st.recursive(LEAVES, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                   st.dictionaries(st.text(max_size=6), inner,
                                                                   max_size=4)),
                    max_leaves=30)


@st.composite
def results_texts(draw):
    """A ``results.json`` of compare whose fields are replaced, removed or nested deep."""
    kind = draw(st.sampled_from(["any", "shaped", "deep", "broken"]))
    if kind == "any":
        return json.dumps(draw(JSON))
    if kind == "deep":
        depth = draw(st.sampled_from([65, 1000, 200_000]))
        return "[" * depth + "]" * depth
    if kind == "broken":
        return draw(st.sampled_from(['{"runs": [', "\xff\xfe", "", "null", '{"runs": NaN}']))
    return json.dumps({"runs": draw(st.one_of(st.lists(JSON, max_size=3), JSON)),
                       "config": draw(st.one_of(st.just({"variants": []}), JSON)),
                       **draw(st.dictionaries(st.sampled_from(["claims", "tables", "study"]),
                                              JSON, max_size=2))})


@FUZZ
@given(text=results_texts())
def test_any_results_file_is_reported_or_refused_in_one_line(tmp_path_factory, capsys, text):
    from sim.report import main

    folder = tmp_path_factory.mktemp("results")
    (folder / "results.json").write_text(text, errors="surrogateescape")
    capsys.readouterr()
    try:
        code = main([str(folder), "--no-plots", "--quiet"])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code in (0, 2) and "Traceback" not in err, err
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err


@pytest.fixture(scope="module")
def model_copy(tmp_path_factory):
    from sim.core.model import GENERATED_DIR

    folder = tmp_path_factory.mktemp("model") / "arm2"
    shutil.copytree(GENERATED_DIR / "arm2", folder)
    return folder, (folder / "manifest.json").read_text()


@FUZZ
@given(data=st.data())
def test_any_manifest_is_loaded_or_named_in_one_line(model_copy, data):
    from sim.core.model import (
        ManifestError,
        ModelNotGeneratedError,
        StaleModelError,
        load_model,
    )

    folder, original = model_copy
    manifest = json.loads(original)
    kind = data.draw(st.sampled_from(["field", "any", "deep"]))
    if kind == "field":
        key = data.draw(st.sampled_from(sorted(manifest)))
        manifest[key] = data.draw(JSON)
        text = json.dumps(manifest)
    elif kind == "any":
        text = json.dumps(data.draw(JSON))
    else:
        text = "{" * 1 + '"a": ' + "[" * 100_000 + "]" * 100_000 + "}"
    (folder / "manifest.json").write_text(text)
    try:
        load_model(folder)
    except (ManifestError, ModelNotGeneratedError, StaleModelError) as err:
        assert len(str(err).splitlines()) == 1, err
    except ValueError as err:  # a parameter default the checks let through, named
        assert len(str(err).splitlines()) == 1, err
    finally:
        (folder / "manifest.json").write_text(original)


# --- NPZ --------------------------------------------------------------------------------

ARRAYS = st.one_of(
    st.builds(np.zeros, st.tuples(st.integers(0, 5))),
    st.builds(np.zeros, st.tuples(st.integers(0, 5), st.integers(0, 3))),
    st.just(np.array(["a", "b"])),
    st.just(np.array(3.0)),
    st.just(np.zeros((2, 2, 2))),
)


def _npy(array) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, array)
    return buffer.getvalue()


def _object_npy() -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    return buffer.getvalue()


@st.composite
def npz_files(draw, real: bytes):
    """Members of a real saved run, some replaced, removed, truncated, compressed or added."""
    with zipfile.ZipFile(io.BytesIO(real)) as z:
        members = {info.filename: z.read(info) for info in z.infolist()}
    for name in draw(st.lists(st.sampled_from(sorted(members)), max_size=3, unique=True)):
        action = draw(st.sampled_from(["remove", "replace", "truncate", "object"]))
        if action == "remove":
            del members[name]
        elif action == "replace":
            members[name] = _npy(draw(ARRAYS))
        elif action == "truncate":
            members[name] = members[name][:draw(st.integers(0, len(members[name])))]
        else:
            members[name] = _object_npy()
    if draw(st.booleans()):
        members[draw(st.sampled_from(["x.txt", "evil.npy", "../up.npy"]))] = b"\0" * 64
    buffer = io.BytesIO()
    method = draw(st.sampled_from([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED]))
    with zipfile.ZipFile(buffer, "w", compression=method) as z:
        for name, raw in members.items():
            z.writestr(name, raw)
    return buffer.getvalue()


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory):
    from sim.compare import main

    out = tmp_path_factory.mktemp("run") / "R"
    assert main(["--duration", "0.02", "--dt", "1e-3", "--no-plots", "--case", "I",
                 "--controller", "lqrt", "--quiet", "--out", str(out)]) == 0
    return (out / "trajectories" / "I_lqrt.npz").read_bytes()


def test_saved_run_fuzz(saved_run, tmp_path_factory):
    from sim.core.saved_runs import read_trajectory

    folder = tmp_path_factory.mktemp("npz")

    @FUZZ
    @given(blob=npz_files(saved_run))
    def fuzz(blob):
        path = folder / "run.npz"
        path.write_bytes(blob)
        try:
            run = read_trajectory(path)
            run.points(run.q[0], run.p) if hasattr(run, "points") and run.q.size else None
        except ValueError as err:
            assert len(str(err).splitlines()) == 1, err

    fuzz()

"""Issue #25 rows 12-15 and 20: every file is read with size and depth limits
(armctl/base/bounded.py), every TOML integer is bounded before use, and a profile that
leaves the run nothing to do is refused before any work, the same way by every command."""
import json
import shutil

import pytest

from armctl.base.bounded import BoundedReadError, check_depth, read_json, read_toml

SHORT = ["--duration", "0.2", "--dt", "1e-3", "--no-plots", "--case", "I", "--controller", "lqrt"]


def _one_line(main, argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1, err
    return err[0]


# --- the reader

def test_an_endless_file_is_cut_at_the_limit():
    with pytest.raises(BoundedReadError, match="larger than the 1 MiB"):
        read_toml("/dev/zero")


def test_json_nested_beyond_the_limit_is_refused_however_deep(tmp_path):
    for depth in (65, 200_000):
        (tmp_path / "deep.json").write_text("[" * depth + "]" * depth)
        with pytest.raises(BoundedReadError, match="nested more than 64 levels deep"):
            read_json(tmp_path / "deep.json")
    (tmp_path / "ok.json").write_text("[" * 64 + "]" * 64)
    read_json(tmp_path / "ok.json")


def test_toml_nested_beyond_the_limit_is_refused(tmp_path):
    (tmp_path / "deep.toml").write_text("a = " + "[" * 200_000 + "]" * 200_000 + "\n")
    with pytest.raises(BoundedReadError, match="nested more than 64 levels deep"):
        read_toml(tmp_path / "deep.toml")


def test_check_depth_counts_objects_and_lists():
    check_depth({"a": [{"b": [1]}]}, limit=4)
    with pytest.raises(BoundedReadError):
        check_depth({"a": [{"b": [1]}]}, limit=3)


# --- row 12: --hardware /dev/zero

def test_an_endless_hardware_profile_is_one_line(capsys):
    from sim.compare import main

    line = _one_line(main, [*SHORT, "--hardware", "/dev/zero"], capsys)
    assert "--hardware" in line and "larger than the 1 MiB" in line


# --- row 13: TOML integers bounded before use

@pytest.mark.parametrize("section, key, value", [
    ("actuator", "torque_limit", "1" + "0" * 400),
    ("plant", "viscous", "[0.1, 1" + "0" * 400 + "]"),
    ("sensor", "encoder_counts", "1" + "0" * 400),
    ("sensor", "encoder_counts", "1" + "0" * 5000),  # beyond Python's digit limit too
])
def test_a_huge_toml_integer_is_one_line_before_any_work(tmp_path, capsys, section, key, value):
    from sim.compare import main

    (tmp_path / "p.toml").write_text(f"[{section}]\n{key} = {value}\n")
    line = _one_line(main, [*SHORT, "--hardware", str(tmp_path / "p.toml"),
                            "--out", str(tmp_path / "res")], capsys)
    assert "--hardware" in line and (f"{section}.{key}" in line or "not a valid TOML" in line)
    assert not (tmp_path / "res").exists()


# --- rows 14 and 15: a delay or period that leaves the run nothing to do

@pytest.mark.parametrize("command", ["compare", "robustness", "tune", "hardware"])
@pytest.mark.parametrize("profile, needle", [
    ("[controller]\nperiod = 0.001\ndelay = 1000\n", "no torque would reach the arm"),
    ("[controller]\nperiod = 100.0\n", "longer than the run"),
])
def test_a_profile_that_leaves_the_run_nothing_is_refused_everywhere(tmp_path, capsys, command,
                                                                    profile, needle):
    import importlib

    main = importlib.import_module(f"sim.{command}").main
    (tmp_path / "p.toml").write_text(profile)
    flag = "--profiles" if command == "hardware" else "--hardware"
    argv = ["--duration", "0.2", "--dt", "1e-3", flag, str(tmp_path / "p.toml"),
            "--out", str(tmp_path / "res")]
    line = _one_line(main, argv, capsys)
    assert flag in line and needle in line, line
    assert not (tmp_path / "res").exists()


# --- row 20: a results.json or manifest emptied, retyped or nested 200,000 deep

@pytest.fixture
def results(tmp_path):
    from sim.compare import main

    assert main([*SHORT, "--quiet", "--out", str(tmp_path / "R")]) == 0
    return tmp_path / "R"


@pytest.mark.parametrize("edit", ["empty runs", "retyped runs", "deep"])
def test_a_broken_results_file_is_one_line(results, capsys, edit):
    from sim.report import main

    data = json.loads((results / "results.json").read_text())
    if edit == "empty runs":
        data["runs"] = []
        text = json.dumps(data)
    elif edit == "retyped runs":
        data["runs"] = [1, 2]
        text = json.dumps(data)
    else:
        text = "[" * 200_000 + "]" * 200_000
    (results / "results.json").write_text(text)
    capsys.readouterr()
    code = None
    try:
        code = main([str(results), "--no-plots"])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "results.json" in err[0], err


def test_a_manifest_nested_200000_deep_is_one_line(tmp_path):
    from sim.core.model import GENERATED_DIR, ManifestError, load_model

    shutil.copytree(GENERATED_DIR / "arm2", tmp_path / "arm2")
    (tmp_path / "arm2" / "manifest.json").write_text("[" * 200_000 + "]" * 200_000)
    with pytest.raises(ManifestError, match="nested more than 64 levels deep") as err:
        load_model(tmp_path / "arm2")
    assert len(str(err.value).splitlines()) == 1

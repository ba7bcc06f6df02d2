"""``armctl export``: a run that writes and checks, and bad input refused with one line."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from sim.cli.export import main

ROOT = Path(__file__).resolve().parents[2]


def _refused(argv, capsys) -> str:
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_export_check_writes_the_files_and_finds_the_engine_bit_for_bit(tmp_path, capsys):
    out = tmp_path / "ct"
    code = main(["--controller", "computed_torque", "--hardware", "lab_2dof", "--duration",
                 "0.05", "--prefix", "arm2_ct", "--out", str(out), "--check"])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert {"arm2_ct.h", "arm2_ct.c", "harness.c", "Makefile", "check.json",
            "harness.csv"} <= {p.name for p in out.iterdir()}
    assert "bit for bit" in printed and "sizeof(arm2_ct_state) = " in printed
    check = json.loads((out / "check.json").read_text())
    assert check["bitwise"] and check["steps"] == 500
    # armctl's own folder is replaced by the next export
    assert main(["--controller", "lqrt", "--hardware", "lab_2dof", "--out", str(out)]) == 0
    assert {"lqrt.h", "lqrt.c"} <= {p.name for p in out.iterdir()}
    assert not (out / "arm2_ct.c").exists()


def _profile(tmp_path, text: str) -> str:
    path = tmp_path / "profile.toml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("argv, flag, reason", [
    (["--prefix", "2fast"], "--prefix", "is not a C identifier"),
    (["--prefix", "static"], "--prefix", "is a C keyword"),
    (["--prefix", "my-law"], "--prefix", "is not a C identifier"),
    (["--prefix", "harness"], "--prefix", "the harness's own name"),
    (["--prefix", "a_prefix_much_too_long_for_c99"], "--prefix", "at most 21"),
    (["--hardware", "ideal"], "--hardware", "sampled-data controller"),
    (["--hardware", None], "--hardware", "no profile was given"),
    (["--hardware", "PERIOD"], "--hardware", "must be a whole multiple of the step dt"),
    (["--scenario", str(ROOT / "scenarios" / "arm2_points.toml"), "--duration", "200"],
     "--duration", "which the C tabulates at every control instant"),
    (["--case", "I", "II"], "unrecognized arguments", "II"),
    (["--case", "IV"], "--case", "invalid choice: 'IV'"),
    (["--controller", "pid"], "--controller", "invalid choice"),
])
def test_bad_input_exits_2_with_one_line(argv, flag, reason, tmp_path, capsys):
    base = {"--controller": "ismc", "--hardware": "lab_2dof", "--out": str(tmp_path / "o")}
    given = (dict(zip(argv[::2], argv[1::2])) if argv[0] != "--case"
             else {argv[0]: argv[1:]})
    if given.get("--hardware") == "PERIOD":
        given["--hardware"] = _profile(tmp_path, "[controller]\nperiod = 0.00015\n")
    merged = {**base, **given}
    flat = []
    for key, value in merged.items():
        if value is None:
            continue
        flat += [key, *value] if isinstance(value, list) else [key, value]
    err = _refused(flat, capsys)
    assert flag in err and reason in err, err
    assert not (tmp_path / "o").exists()


def test_an_out_folder_holding_other_files_is_refused(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    err = _refused(["--controller", "ismc", "--hardware", "lab_2dof", "--out", str(out)], capsys)
    assert "--out" in err and "notes.txt" in err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


def test_a_law_with_an_operation_c_cannot_write_is_refused_naming_it(tmp_path, capsys,
                                                                       monkeypatch):
    """A law whose expression holds an operation the engine's C writer has no C for (here
    erfinv, wrapped around a designed ISMC) exits 2 naming the law and the operation."""
    import casadi as ca

    import sim.export.write as write

    class Erfinv:
        def __init__(self, law):
            self.law, self.name, self.n_states = law, law.name, law.n_states

        def output(self, x, xi, ref):
            return self.law.output(x, xi, ref) + 1e-300 * ca.erfinv(ca.tanh(x[0]))

        def __getattr__(self, name):
            return getattr(self.law, name)

    designed = write.design
    monkeypatch.setattr(write, "design", lambda spec: Erfinv(designed(spec)))
    err = _refused(["--controller", "ismc", "--hardware", "lab_2dof", "--out",
                    str(tmp_path / "o")], capsys)
    assert "--controller" in err and "ismc on arm2 cannot be exported" in err
    assert "ERFINV" in err
    assert not (tmp_path / "o").exists()

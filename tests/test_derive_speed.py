"""The fast paths of derive give what the plain ones give (issue 23, item 4).

``make derive`` (``python -m derive --committed``) derives the committed models in one
command: shared SymPy work (the kinetic terms of arms that differ only in ``q1_zero``,
Appendix II's printed linearisation) and worker processes. The SymPy -> CasADi translation
computes SymPy's sort keys itself (:func:`derive.codegen.to_casadi.sort_key`). Each is held
here against the plain route; ``tests/test_freshness.py`` holds every committed folder
against ``write_model`` alone.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import pytest
import sympy as sp

import derive.codegen.batch as batch
import derive.codegen.chain as codegen_chain
import derive.codegen.forked as forked
import derive.codegen.to_casadi as to_casadi
import derive.planar.lagrange as lagrange
from bench.pinocchio_reference import REAL_ARMS, ROBOTS
from derive.__main__ import main
from derive.chain.arm import serial_arm
from derive.chain.dynamics import derive_serial
from derive.chain.extract import extract_chain
from derive.chain.regressor import derive_regression
from derive.chain.urdf import read_urdf
from derive.codegen.batch import COMMITTED, Outcome, WorkerError, derive_models, plan
from derive.codegen.chain import write_urdf_model
from derive.codegen.planar import _printed_state_space, build_functions
from derive.planar.arm import planar_arm
from derive.planar.hand_linearisation import (
    hand_state_space,
    hand_symbols,
    printed_terms,
)
from derive.planar.regressor import derive_planar_regression
from sim.core.model import GENERATED_DIR

ROOT = Path(__file__).resolve().parent.parent


def _nodes(*exprs) -> set:
    found = set()
    for expr in exprs:
        for entry in (expr if isinstance(expr, sp.MatrixBase) else [expr]):
            found.update(sp.preorder_traversal(entry))
    return found


def _edge_cases() -> list:
    x, y, z = sp.symbols("x y z", real=True)
    a, b = sp.symbols("a b", commutative=False)
    d = sp.Dummy("d")
    return [x, -x, 2 * x, -2 * x * y, sp.Rational(1, 3) * x * y * z, 2.5 * x * y,
            x * y ** 2, (x + y) * z, (x + 1) * (y - 1) * x, sp.sin(x) * sp.cos(y),
            x ** -1 * y, sp.exp(x) * y, sp.pi * x * y, a * b * x, d * x, sp.Float(0.5) * d * y,
            x * y, y * x, sp.sign(x) * y, sp.Mul(x, y, evaluate=False), sp.S.Half * x * y,
            (x * y) ** 2, (x * y) ** 2 * z, x * y + (x * y) ** 2, (x + y) * (x - y) * z,
            (x + y) * (x + z), 3 * (x + y) * (x + z) * sp.cos(x + y), x ** 2, x ** -1,
            x ** sp.Rational(1, 2), x ** 2.5, x ** y, d ** 2, sp.exp(x) ** 2, 2 * x ** 2 * y ** 3,
            sp.Rational(1, 2) ** x, 2.5 * x ** 2, -x ** 3, x + y, x + y + z, x - y, 2 * x + 3,
            (x + y) * (2 * x + 3), (x + y) ** 2 * (x + y + z), 1 + 2 * x]


def test_sort_key_is_sympys_on_every_node_of_a_derivation():
    """Every node of the 3-link arm's M, C, V, G, energies and regressor, of the 2-link
    arm hanging, of UR5's Newton-Euler and regressor tapes (floats of its URDF), and the
    edge cases (signs, rationals, floats, powers, sums as factors, non-commutative and dummy
    symbols): the same key as ``sympy.default_sort_key``."""
    nodes = set()
    for n, q1_zero in ((3, "horizontal"), (2, "hanging")):
        arm = planar_arm(n, q1_zero)
        eom = lagrange.derive_equations(arm)
        nodes |= _nodes(eom.M, eom.C, eom.V, eom.G, eom.T, eom.P,
                        derive_planar_regression(arm).Y)
    chain = serial_arm(extract_chain(read_urdf(ROBOTS / REAL_ARMS["ur5"][0]),
                                     tip=REAL_ARMS["ur5"][1]))
    for tape in (derive_serial(chain).tape, derive_regression(chain).tape):
        nodes |= _nodes(*(expr for _, expr in tape.assignments))
    nodes |= _nodes(*_edge_cases())
    assert len(nodes) > 5000
    memo = {}

    def key_of(expr):
        if expr not in memo:
            memo[expr] = to_casadi.sort_key(expr, key_of)
        return memo[expr]
    wrong = [e for e in nodes if key_of(e).value() != sp.default_sort_key(e)]
    assert not wrong, wrong[:5]
    every = list(nodes)  # sums, products, powers of products, symbols, numbers mixed
    assert sorted(every, key=key_of) == sorted(every, key=sp.default_sort_key)


def test_translation_is_the_one_of_sympys_keys(monkeypatch):
    """The 3-link arm's CasADi functions are the same programs whether the arguments of its
    sums and products are ordered by :func:`to_casadi.sort_key` or by SymPy's own key."""
    fast = {name: fun.serialize() for name, fun in build_functions(planar_arm(3)).items()}
    monkeypatch.setattr(to_casadi, "sort_key", lambda expr, key_of=None: sp.default_sort_key(expr))
    plain = {name: fun.serialize() for name, fun in build_functions(planar_arm(3)).items()}
    assert fast == plain


@pytest.mark.parametrize("q1_zero", ["hanging", "upright"])
def test_shared_kinetic_terms_equal_a_fresh_derivation(q1_zero, monkeypatch):
    """The arm hanging (upright) derived after the horizontal one, sharing its T, M, C, V,
    equals the arm derived alone; and its kinetic energy is the one of its own angles."""
    lagrange.derive_equations(planar_arm(2))
    shared = lagrange.derive_equations(planar_arm(2, q1_zero))
    monkeypatch.setattr(lagrange, "_KINETIC", {})
    sp.core.cache.clear_cache()
    alone = lagrange.derive_equations(planar_arm(2, q1_zero))
    for name in ("M", "C", "V", "G", "T", "P"):
        assert getattr(shared, name) == getattr(alone, name), name
    assert shared.T == lagrange.kinetic_energy(planar_arm(2, q1_zero))
    assert shared.G != lagrange.derive_equations(planar_arm(2)).G  # q1_zero does matter
    shared.M[0, 0] = 0  # the copies handed out are the caller's own
    assert lagrange.derive_equations(planar_arm(2, q1_zero)).M == alone.M


def test_printed_linearisation_is_simplified_once_and_equals_a_fresh_one():
    s = hand_symbols()
    A, B = hand_state_space(s, printed_terms(s))
    _, A_once, B_once = _printed_state_space()
    assert _printed_state_space()[1] is A_once
    assert A_once == A and B_once == B


def test_plan_keeps_a_group_in_one_worker_and_balances_the_work():
    assert plan(COMMITTED, 2) == [[COMMITTED[1]], [COMMITTED[0], COMMITTED[2], COMMITTED[3]]]
    assert plan(COMMITTED, 1) == [[COMMITTED[1], COMMITTED[0], COMMITTED[2], COMMITTED[3]]]
    assert plan(COMMITTED, 8) == plan(COMMITTED, 2)
    specs = [("a3", 3, "horizontal"), ("b3", 3, "hanging"), ("a1", 1, "horizontal"),
             ("a2", 2, "horizontal")]
    assert plan(specs, 2) == [[specs[0], specs[1]], [specs[3], specs[2]]]


def test_committed_writes_the_committed_bytes(tmp_path):
    """``python -m derive --committed`` (``make derive``), two workers, into a temporary
    folder: every file of every committed model, the manifests included, byte for byte."""
    out = tmp_path / "generated"
    done = subprocess.run([sys.executable, "-m", "derive", "--committed", "--out", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert [line.split(":")[0] for line in lines] == [f"derived {n}" for n, _, _ in COMMITTED]
    assert sorted(p.name for p in out.iterdir()) == sorted(n for n, _, _ in COMMITTED)
    for name, _, _ in COMMITTED:
        committed = sorted(p.name for p in (GENERATED_DIR / name).iterdir())
        assert sorted(p.name for p in (out / name).iterdir()) == committed, name
        for file in committed:
            assert (out / name / file).read_bytes() == (GENERATED_DIR / name / file).read_bytes(), \
                f"{name}/{file}"


@pytest.mark.parametrize("flag", [["--links", "2"], ["--q1-zero", "hanging"], ["--urdf", "x"],
                                  ["--tip", "t"], ["--name", "n"], ["--strict"], ["--force"]])
def test_committed_takes_no_single_model_flag(flag, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--committed", *flag])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"argument {flag[0]}: not with --committed" in err


def test_committed_refuses_a_foreign_folder_before_any_work(tmp_path, capsys):
    (tmp_path / "arm3").mkdir()
    (tmp_path / "arm3" / "notes.txt").write_text("mine")
    assert main(["--committed", "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "notes.txt" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm3"]


def test_a_worker_that_dies_is_named(tmp_path, monkeypatch):
    def fake(name, links, q1_zero, root):
        if name == "arm3":
            os._exit(3)
        return Outcome(name, str(root / name), 0, links=links, functions=1, seconds=0.0)
    monkeypatch.setattr(batch, "_derive_one", fake)
    with pytest.raises(WorkerError, match=r"deriving arm3 ended with status 3"):
        derive_models(COMMITTED, tmp_path, jobs=2)


def test_sigterm_ends_the_workers_and_leaves_no_temporary_folder(tmp_path):
    out = tmp_path / "generated"
    proc = subprocess.Popen([sys.executable, "-m", "derive", "--committed", "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    children_file = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
    workers: list[int] = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(workers) < 2 and proc.poll() is None:
        workers = [int(p) for p in children_file.read_text().split()] if children_file.exists() else []
        time.sleep(0.01)
    assert len(workers) == 2, "the two workers never started"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    for pid in workers:
        assert not Path(f"/proc/{pid}").exists() or "Z" in Path(f"/proc/{pid}/stat").read_text().split()[2]
    left = sorted(p.name for p in out.iterdir()) if out.exists() else []
    assert not [name for name in left if name.startswith(".")], left  # no temporary folder
    for name in left:  # a model finished before the signal is whole
        assert json.loads((out / name / "manifest.json").read_text())["model"] == name


def test_the_translation_of_a_product_keeps_its_numbers():
    """A product whose keys are computed here still translates to its value."""
    x, y = sp.symbols("x y", real=True)
    sx, sy = ca.SX.sym("x"), ca.SX.sym("y")
    fun = ca.Function("e", [sx, sy], [to_casadi.SympyToCasadi({x: sx, y: sy})(
        -2.5 * x * y ** 2 + (x + 1) * y)])
    assert float(fun(3.0, 2.0)) == pytest.approx(-2.5 * 3 * 4 + 4 * 2)


def test_a_regressor_built_in_a_forked_process_writes_the_same_bytes(tmp_path):
    """``--urdf``'s regressor built in a forked child (two jobs) and sent back as tapes: the
    folder is the one of a single process, byte for byte (UR5: floats, every function)."""
    urdf, tip = ROBOTS / REAL_ARMS["ur5"][0], REAL_ARMS["ur5"][1]
    write_urdf_model(urdf, tmp_path / "one" / "ur5", tip=tip, jobs=1)
    write_urdf_model(urdf, tmp_path / "two" / "ur5", tip=tip, jobs=2)
    files = sorted(p.name for p in (tmp_path / "one" / "ur5").iterdir())
    assert files == sorted(p.name for p in (tmp_path / "two" / "ur5").iterdir())
    for file in files:
        assert (tmp_path / "one" / "ur5" / file).read_bytes() == \
            (tmp_path / "two" / "ur5" / file).read_bytes(), file


def test_a_forked_regressor_that_dies_is_named_and_nothing_is_written(tmp_path, monkeypatch):
    monkeypatch.setattr(codegen_chain, "_regressor_functions", lambda arm: os._exit(5))
    with pytest.raises(WorkerError, match=r"building the regressor ended with status 5"):
        write_urdf_model(ROOT / "models" / "paper_arm2.urdf", tmp_path / "arm", jobs=2)
    assert list(tmp_path.iterdir()) == []


def test_a_forked_tape_is_checked_like_any_tape():
    """What comes back from the child is rebuilt by ``function_from_tape``, which refuses an
    instruction outside the arithmetic ones."""
    import multiprocessing

    from armctl.base.tape import TapeError

    x = ca.SX.sym("x")
    receive, send = multiprocessing.Pipe(duplex=False)
    forked._send(send, {"f": ca.Function("f", [x], [ca.sin(x) * 2])})
    assert float(forked._receive(receive)["f"](0.5)) == pytest.approx(2 * 0.479425538604203)
    bad = ca.Function("f", [x], [ca.sin(x)])
    header = {"f": {"name": "f", "in": ["i0"], "out": ["o0"], "arrays": {}}}
    tape = forked.tape_of(bad)
    tape["ops"] = tape["ops"].copy()
    tape["ops"][1, 0] = 9999  # no such operation
    for part in forked.TAPE_KEYS:
        header["f"]["arrays"][part] = [str(tape[part].dtype), list(tape[part].shape)]
    send.send_bytes(json.dumps(header).encode())
    for part in forked.TAPE_KEYS:
        send.send_bytes(tape[part].tobytes())
    with pytest.raises(TapeError):
        forked._receive(receive)


def test_the_bench_prints_each_target_its_value_its_verdict_and_explains_a_miss():
    from bench.derivation import format_report

    def entry(wall, cpu):
        return {"wall": {"best": wall, "median": wall + 0.5, "repeats": [wall, wall + 1]},
                "cpu": {"best": cpu, "repeats": [cpu]}}
    res = {"committed": entry(2.5, 3.4), "separate": entry(10.0, 9.5), "panda": entry(3.6, 3.9),
           "startup": entry(0.9, 0.8), "identical": True, "load_before": 0.5,
           "load_after": 1.5, "cores": 2, "stages": [["imports", 0.7], ["Newton-Euler", 0.6]]}
    lines = format_report(res).splitlines()
    assert any(line.startswith("make derive") and "2.50 s" in line and "<= 5 s" in line
               and line.endswith("PASS") for line in lines)
    assert any(line.startswith("python -m derive --urdf, 7 joints") and "3.60 s" in line
               and "<= 3 s" in line and line.endswith("FAIL") for line in lines)
    miss = [line for line in lines if "miss" in line]
    assert len(miss) == 1 and "urdf_7_joints" in miss[0] and "3.90 s CPU" in miss[0]
    assert any("4.00x faster in wall" in line and "the same files: yes" in line for line in lines)
    assert any(line.startswith("make derive: python -m derive --committed")
               and line.split()[-3:] == ["2.50", "3.00", "3.40"] for line in lines)

"""``python -m bench.derivation``: time ``python -m derive`` against SymPy's own route.

The baseline is what a SymPy user would write: ``sympy.physics.mechanics``
``LagrangesMethod`` for the same planar arm of uniform rods, then
``to_linearizer().linearize()`` for A and B (symbolic, unsimplified). Ours is
the whole ``python -m derive --links N`` process, code generation included.
Both are measured in this one run; the ratio is what to read.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import sympy as sp
from sympy.physics import mechanics as me

REPO = Path(__file__).resolve().parent.parent


def sympy_lagranges_method(n: int) -> float:
    """Seconds for LagrangesMethod + Linearizer on an n-link arm of uniform rods."""
    start = time.perf_counter()
    q = me.dynamicsymbols(f"q1:{n + 1}")
    dq = me.dynamicsymbols(f"q1:{n + 1}", 1)
    tau = sp.symbols(f"tau1:{n + 1}")
    m = sp.symbols(f"m1:{n + 1}")
    l = sp.symbols(f"l1:{n + 1}")
    g = sp.Symbol("g")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    frames, joint, bodies, loads = [], O, [], []
    parent = N
    for i in range(n):
        A = parent.orientnew(f"A{i}", "Axis", [q[i], parent.z])
        A.set_ang_vel(parent, dq[i] * parent.z)
        com = joint.locatenew(f"C{i}", l[i] / 2 * A.x)
        com.v2pt_theory(joint, N, A)
        inertia = me.inertia(A, 0, 0, m[i] * l[i] ** 2 / 12)
        bodies.append(me.RigidBody(f"B{i}", com, A, m[i], (inertia, com)))
        loads.append((com, -m[i] * g * N.y))
        loads.append((A, tau[i] * A.z - (tau[i + 1] * A.z if i + 1 < n else 0)))
        tip = joint.locatenew(f"J{i + 1}", l[i] * A.x)
        tip.v2pt_theory(joint, N, A)
        frames.append(A)
        joint, parent = tip, A
    L = me.Lagrangian(N, *bodies)
    method = me.LagrangesMethod(L, q, forcelist=loads, frame=N)
    method.form_lagranges_equations()
    linearizer = method.to_linearizer(q_ind=q, qd_ind=dq)
    op = {**{qi: 0 for qi in q}, **{d: 0 for d in dq}, **{sp.diff(d): 0 for d in dq}}
    linearizer.linearize(A_and_B=True, op_point=op)
    return time.perf_counter() - start


def ours(n: int) -> float:
    """Seconds for the whole ``python -m derive --links n`` process into a temp folder."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "derive", "--links", str(n), "--out",
                        str(Path(tmp) / f"arm{n}")], check=True, cwd=REPO, capture_output=True)
        return time.perf_counter() - start


def ours_in_process(n: int) -> float:
    """Seconds for ``derive.codegen.planar.write_model`` (derivation, Jacobians, CasADi, C,
    manifest)."""
    from derive.codegen.planar import write_model

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        write_model(n, Path(tmp) / f"arm{n}")
        return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.derivation", description=__doc__)
    parser.add_argument("--repeat", type=int, default=3, help="runs per measurement (best is kept)")
    args = parser.parse_args(argv)
    print("links  derive, whole process (s)  derive, in process (s)  "
          "SymPy LagrangesMethod + Linearizer, in process (s)  SymPy / ours in process")
    for n in (2, 3):
        whole = min(ours(n) for _ in range(args.repeat))
        inside = min(ours_in_process(n) for _ in range(args.repeat))
        baseline = min(sympy_lagranges_method(n) for _ in range(args.repeat))
        print(f"{n:5d}  {whole:29.2f}  {inside:22.2f}  {baseline:50.2f}  {baseline / inside:22.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

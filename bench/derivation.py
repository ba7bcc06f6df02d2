"""``python -m bench.derivation``: how long a user waits for ``make derive`` and ``--urdf``.

Issue 23, item 4. Timed as whole processes, in interleaved rounds (the best round is kept,
:mod:`bench.timing`), each writing into a temporary folder:

- **make derive**: its command, ``python -m derive --committed`` (the four committed
  planar models, one worker process per core), against the anchor of the same run: the
  four commands ``make derive`` ran before, one process per model (``--links 2``,
  ``--links 3``, ``--links 2 --q1-zero hanging``, ``... upright``), summed. Both write the
  same bytes (``tests/test_derive_speed.py``). Target: <= 5 s wall.
- **a 7-joint URDF**: ``python -m derive --urdf`` on the Panda of example-robot-data (to
  ``panda_link8``). Target: <= 3 s wall.
- **start-up**: a process that only imports what derive imports (SymPy, CasADi, NumPy,
  derive's modules), the floor under both.

Wall time is per machine (what a user waits for; ``--committed`` uses both cores), CPU
time (user + system of the process and its children) is the work summed over cores. A
miss is explained from the same run: the load average, CPU against wall, and where the
Panda's time goes, stage by stage, in one more process (``--stages``, CPU of its thread).

The SymPy baseline (``--sympy``, not in ``make bench``) is what a SymPy user would write:
``sympy.physics.mechanics`` ``LagrangesMethod`` for the same planar arm of uniform rods,
then ``to_linearizer().linearize()`` for A and B, against ``write_model`` in process.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from bench.published import results_path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = Path(__file__).resolve().parent / "derivation_results.json"
#: (URDF below example-robot-data's robots/, tip): the 7-joint arm of the target.
PANDA = ("panda_description/urdf/panda.urdf", "panda_link8")
#: Targets (s, wall, per machine).
TARGETS = {"make_derive": 5.0, "urdf_7_joints": 3.0}
#: The commands ``make derive`` ran before ``--committed`` (one process per model).
SEPARATE = (["--links", "2", "--out", "arm2"], ["--links", "3", "--out", "arm3"],
            ["--links", "2", "--q1-zero", "hanging", "--out", "arm2_hanging"],
            ["--links", "2", "--q1-zero", "upright", "--out", "arm2_upright"])
STARTUP = "import derive.codegen.batch, derive.codegen.chain, derive.codegen.planar"


def _derive(args: list[str]) -> list[str]:
    return [sys.executable, "-W", "ignore", "-m", "derive", *args, "--quiet"]


def _panda_urdf() -> Path:
    from bench.pinocchio_reference import ROBOTS

    return ROBOTS / PANDA[0]


def _timed(cmd: list[str]) -> dict:
    from bench.timing import time_process

    out = time_process(cmd, env={"PYTHONPATH": str(REPO)}, cwd=REPO)
    if out.get("error"):
        raise RuntimeError(f"{' '.join(cmd)} failed: {out['error']}")
    return out


def _sum(runs: list[dict]) -> dict:
    return {"wall": sum(r["wall"] for r in runs), "cpu": sum(r["cpu"] for r in runs),
            "load_average_after": runs[-1]["load_average_after"]}


def measure(rounds: int, root: Path) -> dict:
    """The four processes of the module docstring, ``rounds`` interleaved rounds; each
    entry ``{"wall": Repeats, "cpu": Repeats, "runs": [per round]}`` (s)."""
    from bench.timing import Repeats, interleaved

    urdf = _panda_urdf()

    def committed():
        return _timed(_derive(["--committed", "--out", str(root / "committed")]))

    def separate():
        return _sum([_timed(_derive([*a[:-1], str(root / "separate" / a[-1])]))
                     for a in SEPARATE])

    def panda():
        return _timed(_derive(["--urdf", str(urdf), "--tip", PANDA[1], "--out",
                               str(root / "panda")]))

    def startup():
        return _timed([sys.executable, "-c", STARTUP])

    runs = interleaved({"committed": committed, "separate": separate, "panda": panda,
                        "startup": startup}, rounds, keep=True)
    out = {}
    for name, entry in runs.items():
        wall, cpu = Repeats(), Repeats()
        for run in entry["results"]:
            wall.add(run["wall"])
            cpu.add(run["cpu"])
        out[name] = {"wall": wall.as_dict(), "cpu": cpu.as_dict(), "runs": entry["results"]}
    out["identical"] = _same_files(root / "committed", root / "separate")
    return out


def _same_files(a: Path, b: Path) -> bool:
    names = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    return names == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file()) and all(
        (a / n).read_bytes() == (b / n).read_bytes() for n in names)


def stages(out: Path) -> dict:
    """CPU seconds (this thread) of each stage of ``python -m derive --urdf`` on the Panda,
    in this process, from its start: what a miss of the 3 s target is spent on."""
    from bench.timing import Stopwatch

    times = {}
    with Stopwatch() as sw:
        import casadi  # noqa: F401
        import sympy  # noqa: F401

        import derive.codegen.chain as chain
        from derive.chain.arm import serial_arm
        from derive.chain.dynamics import derive_serial
        from derive.chain.extract import extract_chain
        from derive.chain.regressor import derive_regression
        from derive.chain.urdf import read_urdf
        from derive.codegen.artifacts import write_folder
        from derive.codegen.regressor import build_regressor_functions, regressor_fields
    times["imports (SymPy, CasADi, NumPy, derive)"] = sw.cpu
    import numpy as np

    def stage(name, fun, *args):
        with Stopwatch() as sw:
            value = fun(*args)
        times[name] = sw.cpu
        return value

    arm = stage("read the URDF, the chain",
                lambda: serial_arm(extract_chain(read_urdf(_panda_urdf()), tip=PANDA[1])))
    eqs = stage("Newton-Euler, M, C (SymPy)", derive_serial, arm)
    functions = stage("M ... points as CasADi functions", chain.build_serial_functions, arm, eqs)
    reg = stage("regressor (SymPy)", derive_regression, arm)
    functions.update(stage("Y, pi as CasADi functions", build_regressor_functions, arm, reg))
    defaults = np.array([p.default for p in arm.parameters])
    stage("files (CasADi, tapes, C source, manifest)", write_folder, out, functions,
          regressor_fields(arm, functions, defaults))
    return times


def sympy_lagranges_method(n: int) -> float:
    """Seconds for LagrangesMethod + Linearizer on an n-link arm of uniform rods."""
    import sympy as sp
    from sympy.physics import mechanics as me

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


def ours_in_process(n: int) -> float:
    """Seconds for ``derive.codegen.planar.write_model`` (derivation, Jacobians, CasADi, C,
    manifest)."""
    from derive.codegen.planar import write_model

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        write_model(n, Path(tmp) / f"arm{n}")
        return time.perf_counter() - start


def _verdict(value: float, target: float) -> str:
    return "PASS" if value <= target else "FAIL"


def format_report(res: dict) -> str:
    c, s, p, u = (res[k] for k in ("committed", "separate", "panda", "startup"))
    lines = [
        "Derivation as a user waits for it (whole processes, best of "
        f"{len(c['wall']['repeats'])} interleaved rounds; wall per machine, CPU = user + sys "
        "of the process and its children, summed over cores)",
        f"load average {res['load_before']:.2f} before, {res['load_after']:.2f} after; "
        f"{res['cores']} cores",
        "what                                               wall (s)  median  CPU (s)",
        "-------------------------------------------------  --------  ------  -------",
    ]
    for label, entry in (("make derive: python -m derive --committed", c),
                         ("  anchor: the four single commands, summed", s),
                         ("python -m derive --urdf panda.urdf (7 joints)", p),
                         ("start-up: python -c 'import derive ...'", u)):
        lines.append(f"{label:49s}  {entry['wall']['best']:8.2f}  {entry['wall']['median']:6.2f}"
                     f"  {entry['cpu']['best']:7.2f}")
    lines += [
        f"--committed against the four commands: {s['wall']['best'] / c['wall']['best']:.2f}x "
        f"faster in wall, {s['cpu']['best'] / c['cpu']['best']:.2f}x less CPU; the same files: "
        f"{'yes' if res['identical'] else 'NO'}",
        "",
        "target                                  measured (wall)  target   verdict",
    ]
    for key, label, entry in (("make_derive", "make derive", c),
                              ("urdf_7_joints", "python -m derive --urdf, 7 joints", p)):
        best = entry["wall"]["best"]
        lines.append(f"{label:38s}  {best:13.2f} s  <= {TARGETS[key]:.0f} s   "
                     f"{_verdict(best, TARGETS[key])}")
    for key, entry in (("make_derive", c), ("urdf_7_joints", p)):
        best, cpu = entry["wall"]["best"], entry["cpu"]["best"]
        if best > TARGETS[key]:
            lines.append(f"  miss, {key}: {best:.2f} s wall for {cpu:.2f} s CPU (CPU/wall "
                         f"{cpu / best:.2f} on {res['cores']} cores, load average "
                         f"{res['load_after']:.2f}); start-up alone {u['wall']['best']:.2f} s "
                         f"wall, {u['cpu']['best']:.2f} s CPU")
    lines.append("the Panda's stages in one process (CPU s of its thread): " + ", ".join(
        f"{name} {sec:.2f}" for name, sec in res["stages"])
        + f"; total {sum(sec for _, sec in res['stages']):.2f} (in --urdf the regressor's two "
        "run in a forked process beside the others)")
    if "sympy" in res:
        lines += ["", "links  derive in process (s)  SymPy LagrangesMethod + Linearizer (s)  ratio"]
        for row in res["sympy"]:
            lines.append(f"{row['links']:5d}  {row['ours']:21.2f}  {row['sympy']:38.2f}  "
                         f"{row['sympy'] / row['ours']:5.1f}x")
    return "\n".join(lines)


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog or "python -m bench.derivation",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    parser.add_argument("--sympy", action="store_true",
                        help="also time SymPy's LagrangesMethod + Linearizer (2 and 3 links)")
    parser.add_argument("--out", type=results_path, default=DEFAULT_OUT,
                        help=f"results JSON, and .txt beside it (default {DEFAULT_OUT})")
    parser.add_argument("--stages", type=Path, default=None, metavar="FOLDER",
                        help=argparse.SUPPRESS)  # the stage profile's own process
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error(f"argument --rounds: {args.rounds}; at least 1")
    if args.stages is not None:
        print(json.dumps(stages(args.stages)))
        return 0
    import subprocess

    from bench.published import publish
    from bench.timing import machine_info

    root = Path(tempfile.mkdtemp(prefix="armctl-bench-derive-"))
    try:
        start = time.perf_counter()
        load_before = os.getloadavg()[0]
        res = measure(args.rounds, root)
        done = subprocess.run([sys.executable, "-W", "ignore", "-m", "bench.derivation",
                               "--stages", str(root / "stages")], capture_output=True,
                              text=True, cwd=REPO, check=True,
                              env={**os.environ, "PYTHONPATH": str(REPO)})
    finally:
        shutil.rmtree(root, ignore_errors=True)
    res.update(stages=[[name, sec] for name, sec in json.loads(done.stdout).items()],
               load_before=load_before,
               load_after=os.getloadavg()[0], cores=os.cpu_count(), machine=machine_info(),
               targets={k: {"target_s": v, "measured_s": res[e]["wall"]["best"],
                            "verdict": _verdict(res[e]["wall"]["best"], v)}
                        for (k, v), e in zip(TARGETS.items(), ("committed", "panda"))})
    if args.sympy:
        res["sympy"] = [{"links": n, "ours": min(ours_in_process(n) for _ in range(args.rounds)),
                         "sympy": min(sympy_lagranges_method(n) for _ in range(args.rounds))}
                        for n in (2, 3)]
    res["wall_s"] = time.perf_counter() - start
    return publish(args.out, res, format_report(res))


if __name__ == "__main__":
    raise SystemExit(main())

"""``python -m bench.instructions``: instructions per RK4 step of each loop, counted by valgrind.

``perf stat -e instructions`` has no hardware counter in this VM (it prints ``<not
supported>``), so the counts come from valgrind's callgrind (``Ir``: instructions executed,
user space), which does not depend on the machine's load. Each count is a difference of two
whole-process counts that differ only in the number of steps run (50,000 steps; hash seed
fixed), so start-up, loading and building cancel (what is left of the interpreter's own
variation is a few instructions per step):

- 2-link arm, each of ISMC, LQRT, OISMC on Case I: the engine (``Simulator.run``,
  ``record=False``; on this arm it regroups the plant, :mod:`sim.engine.collect`), the engine
  with its measures left out, the engine running the model as derived (``regroup=False``,
  the loop the engine-order C reproduces), the lean C
  (``bench/c/lean_arm2.c``) and the engine-order C (``bench/c/closed_loop.c`` with every
  measure), both C at ``-O3 -march=native`` (the faster build in ``bench.lean_c``);
- UR5 and Panda, ISMC and computed torque on Case I: the engine, and the C/C++ loops of
  :mod:`bench.arm_loops` (Pinocchio ``aba``, ``crba`` + Cholesky, MuJoCo) at ``-O3
  -march=native``.

Every native build, the engine's included, leaves AVX-512 out where the CPU has it (valgrind
decodes none of it, :data:`NATIVE_FLAGS`); every counted process has one BLAS thread (an idle
one spins, and its spinning would be counted) and each workload runs once at both step
counts outside valgrind first, so that nothing is generated or compiled inside a counted
process: two counts of the same workload then agree to the instruction.

The engine's counts include its Python driver's few calls per chunk of steps (one call per
chunk, amortised over thousands of steps). This is where the engine's extra time goes against
the lean C, part by part: the measures (engine against engine without measures), the
operation order and generality of the model and step (engine-order C against lean C), and
what is left (engine without measures against engine-order C without measures is not
measured separately; see ``bench.lean_c`` for the times).
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.published import results_path

__all__ = ["callgrind", "per_step", "run", "format_report", "main"]

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DEFAULT_OUT = HERE / "instructions_results.json"
ARM2_LAWS = ("ismc", "lqrt", "oismc")
ARM_LAWS = ("ismc", "computed_torque")


def _no_avx512() -> tuple[str, ...]:
    """valgrind (3.19) decodes no AVX-512 instruction: on a CPU that has them, every native
    build counted here leaves them out (``-mno-avx512f``; AVX2 and FMA stay)."""
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return ()
    return ("-mno-avx512f",) if re.search(r"\bavx512f\b", flags) else ()


#: The native build of every loop counted: ``-O3 -march=native`` without AVX-512 where the
#: CPU has it (:func:`_no_avx512`).
NATIVE_FLAGS = ("-O3", "-march=native", *_no_avx512())
NATIVE = " ".join(NATIVE_FLAGS)


def _log(message: str) -> None:
    print(f"[bench.instructions] {message}", file=sys.stderr, flush=True)


def callgrind(cmd: list[str], work: Path) -> int:
    """Instructions executed (callgrind's ``Ir``) by the process ``cmd``."""
    out = work / "callgrind.out"
    done = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *cmd],
                          capture_output=True, text=True, cwd=REPO,
                          env={**os.environ, "PYTHONPATH": str(REPO), "PYTHONHASHSEED": "0",
                               # no idle BLAS threads spinning into the count
                               "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"})
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} under valgrind: {done.stderr.strip()[-1000:]}")
    found = re.search(r"Collected : (\d+)", done.stderr)
    if not found:
        raise RuntimeError(f"no instruction count from callgrind for {' '.join(cmd)}")
    out.unlink(missing_ok=True)
    return int(found.group(1))


def warm(make_cmd, counts) -> None:
    """Run ``make_cmd(n)`` for each count once outside valgrind, so that whatever it builds
    and caches for a run of that length (code generated in Python, which callgrind would
    count in one process of the pair and not in the other) is built before the counts."""
    for n in counts:
        subprocess.run(make_cmd(n), check=True, capture_output=True, cwd=REPO,
                       env={**os.environ, "PYTHONPATH": str(REPO)})


def per_step(make_cmd, n1: int, n2: int, work: Path) -> float:
    """``(I(n2) - I(n1)) / (n2 - n1)``: instructions per step of the process ``make_cmd(n)``
    that runs ``n`` steps."""
    return (callgrind(make_cmd(n2), work) - callgrind(make_cmd(n1), work)) / (n2 - n1)


def _child(args) -> int:
    """One workload of ``steps`` steps (run under valgrind by :func:`run`)."""
    import sim.engine.simulator as simulator
    from sim.engine.settings import SimulationSettings

    # the engine's native build too, as NATIVE_FLAGS (the same bits: no contraction either way)
    simulator.NATIVE_COMPILE_FLAGS = (*simulator.NATIVE_COMPILE_FLAGS, *_no_avx512())

    steps, dt = args.steps, 1e-4
    settings = SimulationSettings(dt=dt, duration=steps * dt)
    cache = Path(args.cache)
    if args.arm == "arm2":
        from bench.study import load_study

        study = load_study()
        law = study.laws[args.law]
        run_ = next(r for r in study.runs if r.controller == args.law and r.case == "I")
        ctl = study.controllers[args.law]
        if args.kind == "engine, no measures":
            from bench.targets.kernel import engine_without_measures

            sim = engine_without_measures(study.model, ctl, settings, cache=cache)
        else:
            from sim.engine.simulator import Simulator

            sim = Simulator(study.model, ctl, settings, cache=cache,
                            regroup=False if args.kind in ("engine, as derived",
                                                           "engine-order C") else None)
        inputs = sim.prepare(run_.x0, run_.r)
        if args.kind in ("engine", "engine, no measures", "engine, as derived"):
            sim.run(inputs, record=False)
        elif args.kind == "lean C":
            from bench.lean_c import LeanLoop, lean_run_like

            with LeanLoop(NATIVE_FLAGS) as loop:
                lean_run_like(loop, law, sim, inputs)
        elif args.kind == "engine-order C":
            from bench.baselines.c_loop import STUDY, CLoop

            with CLoop(NATIVE_FLAGS, STUDY) as loop:
                loop.run_like(law, sim, inputs)
        else:
            raise ValueError(f"--kind {args.kind!r}")
        return 0
    from bench.pinocchio_reference import frictionless
    from sim.core.model import load_model
    from sim.core.scenarios import paper_cases
    from sim.engine.layout import reference_input
    from sim.engine.simulator import Simulator
    from sim.studies.common.runs import design_controller

    folder = Path(args.arm)
    model = frictionless(load_model(folder.name, root=folder.parent))
    sim = Simulator(model, design_controller(args.law, model), settings, cache=cache)
    case = paper_cases(model.n)["I"]
    sim.run(sim.prepare(case.x0, reference_input(case)), record=False)
    return 0


def run(n1: int = 1000, n2: int = 51000, c_steps: int = 5000) -> dict:
    """Every count of the module docstring (JSON-ready): the Python processes (the engine,
    and the 2-link C loops called through ctypes) at ``n2`` against ``n1`` steps, the C/C++
    processes of the arms (deterministic) one run of ``c_steps`` against none."""
    from bench.arm_loops import Builds, law_numbers, spec_vector
    from bench.mujoco_arm import joint_order, mujoco_model, save
    from bench.pinocchio_reference import REAL_ARMS, ROBOTS, frictionless, reduced_model
    from bench.targets.large_arms import derive_urdf_arms
    from sim.core.model import load_model
    from sim.core.scenarios import paper_cases
    from sim.engine.layout import reference_input
    from sim.studies.common.runs import design_controller

    if shutil.which("valgrind") is None:
        raise RuntimeError("valgrind is not installed (apt-get install valgrind)")
    work = Path(tempfile.mkdtemp(prefix="armctl-bench-instructions-"))
    cache = work / "cache"
    py = [sys.executable, "-m", "bench.instructions", "--child"]
    try:
        res = {"arm2": {}, "arms": {}, "steps": [n1, n2], "c_steps": c_steps}
        for law in ARM2_LAWS:
            row = {}
            for kind in ("engine", "engine, no measures", "engine, as derived", "lean C",
                         "engine-order C"):
                def cmd(n, kind=kind, law=law):
                    return [*py, "--arm", "arm2", "--law", law, "--kind", kind, "--steps",
                            str(n), "--cache", str(cache)]
                warm(cmd, (n1, n2))
                row[kind] = per_step(cmd, n1, n2, work)
            _log(f"arm2 {law}: " + ", ".join(f"{k} {v:.0f}" for k, v in row.items()))
            res["arm2"][law] = row
        builds = Builds(REPO / ".cache" / "bench", {NATIVE: NATIVE_FLAGS})
        folders = derive_urdf_arms(work)
        for name, folder in folders.items():
            model = frictionless(load_model(folder.name, root=folder.parent))
            urdf, locked = ROBOTS / REAL_ARMS[name][0], model.manifest["source"]["locked_joints"]
            pin_bin = work / f"{name}.pinbin"
            reduced_model(urdf, locked).saveToBinary(str(pin_bin))
            g = dict(zip(model.parameter_names, model.p))["g"]
            mj = mujoco_model(urdf, locked, model.joint_names, 1e-4, g)
            mj_bin, adr = save(mj, work / f"{name}.mjb"), joint_order(mj, model.joint_names)
            case = paper_cases(model.n)["I"]
            res["arms"][name] = {}
            for law in ARM_LAWS:
                numbers = law_numbers(design_controller(law, model))
                row = {}

                def engine(n, law=law):
                    return [*py, "--arm", str(folder), "--law", law, "--kind", "engine",
                            "--steps", str(n), "--cache", str(cache)]
                warm(engine, (n1, n2))
                row["armctl scalar"] = per_step(engine, n1, n2, work)
                spec, mj_spec = work / "loop.spec", work / "loop.mjspec"
                spec_vector(numbers, case.x0, reference_input(case), c_steps, 1e-4).tofile(spec)
                spec_vector(numbers, case.x0, reference_input(case), c_steps, 1e-4,
                            adr).tofile(mj_spec)
                for solver in ("aba", "crba"):   # REPEATS 1 against 0: one run of c_steps
                    base = [str(builds.pinocchio[NATIVE]), str(pin_bin), str(spec), solver]
                    row[f"Pinocchio {solver}"] = (callgrind(base + ["1"], work)
                                                  - callgrind(base + ["0"], work)) / c_steps
                base = [str(builds.mujoco[NATIVE]), str(mj_bin), str(mj_spec)]
                row["MuJoCo"] = (callgrind(base + ["1"], work)
                                 - callgrind(base + ["0"], work)) / c_steps
                _log(f"{name} {law}: " + ", ".join(f"{k} {v:.0f}" for k, v in row.items()))
                res["arms"][name][law] = row
        res["commands"] = builds.commands
    finally:
        shutil.rmtree(work, ignore_errors=True)
    res["valgrind"] = subprocess.run(["valgrind", "--version"], capture_output=True,
                                     text=True).stdout.strip()
    return res


def format_report(res: dict) -> str:
    n1, n2 = res["steps"]
    lines = [f"Instructions per RK4 step (valgrind callgrind Ir; Python processes: {n2} steps "
             f"against {n1}; the arms' C/C++ loops: one run of {res['c_steps']} steps against "
             f"none; C/C++ at {NATIVE})",
             "2-link arm, Case I   engine  no measures  as derived  lean C  engine-order C  "
             "engine/lean  (as derived)  order/lean",
             "-------------------  ------  -----------  ----------  ------  --------------  "
             "-----------  ------------  ----------"]
    for law, r in res["arm2"].items():
        lines.append(f"{law:<19}  {r['engine']:>6.0f}  {r['engine, no measures']:>11.0f}  "
                     f"{r['engine, as derived']:>10.0f}  "
                     f"{r['lean C']:>6.0f}  {r['engine-order C']:>14.0f}  "
                     f"{r['engine'] / r['lean C']:>10.2f}x  "
                     f"{r['engine, as derived'] / r['lean C']:>11.2f}x  "
                     f"{r['engine-order C'] / r['lean C']:>9.2f}x")
    lines += ["arm    law              armctl  Pin. aba  Pin. crba  MuJoCo",
              "-----  ---------------  ------  --------  ---------  ------"]
    for arm, laws in res["arms"].items():
        for law, r in laws.items():
            lines.append(f"{arm:<5}  {law:<15}  {r['armctl scalar']:>6.0f}  "
                         f"{r['Pinocchio aba']:>8.0f}  {r['Pinocchio crba']:>9.0f}  "
                         f"{r['MuJoCo']:>6.0f}")
    lines.append(f"{res['valgrind']}; perf has no instruction counter in this VM")
    return "\n".join(lines)


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog or "python -m bench.instructions",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=results_path, default=DEFAULT_OUT,
                        help=f"results JSON, and .txt beside it (default {DEFAULT_OUT})")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--arm", help=argparse.SUPPRESS)
    parser.add_argument("--law", help=argparse.SUPPRESS)
    parser.add_argument("--kind", default="engine", help=argparse.SUPPRESS)
    parser.add_argument("--steps", type=int, default=1000, help=argparse.SUPPRESS)
    parser.add_argument("--cache", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        return _child(args)
    from bench.published import publish

    start = time.perf_counter()
    res = run()
    res["wall_s"] = time.perf_counter() - start
    return publish(args.out, res, format_report(res))


if __name__ == "__main__":
    raise SystemExit(main())

"""``python -m bench.urdf``: URDF arms, derived and run, against Pinocchio in C++.

For the planar chains of n = 2..7 rods (:func:`derive.planar.urdf.planar_urdf`, the
paper's arm at n = 2), UR5 (6 joints, to ``tool0``) and the Panda arm (7, to
``panda_link8``, fingers locked), all in one run:

- ``python -m derive --urdf`` as a whole process, twice into two folders: seconds
  and whether the two folders are byte-identical;
- the instruction count of the generated ``f``;
- ns per call of ``f`` (the model's C source with ``bench/c/f_per_call.c``) against
  Pinocchio's ``aba`` (``bench/c/pinocchio_aba.cpp``, the model loaded from
  ``saveToBinary``), both ``-O3 -march=native``, run alternately in rounds on the
  same 1,000 seeded states, best round of each;
- ns per closed-loop RK4 step of the engine (ISMC, Case I, 1 s at 0.1 ms, warm);
- for UR5 and Panda, the relative error of M, V, G, f, A, B against Pinocchio at
  1,000 seeded states (:func:`bench.pinocchio_reference.accuracy`).

Pinocchio's headers and libraries come from the ``pin`` wheel; Eigen from Debian's
``libeigen3-dev`` (``/usr/include/eigen3``). The C++ binary is cached under
``.cache/bench/`` by the SHA-256 of its source, flags and Pinocchio's version.
"""
from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from importlib.metadata import distribution, version
from pathlib import Path

import numpy as np

from bench.pinocchio_reference import REAL_ARMS, ROBOTS, accuracy, reduced_model
from bench.published import results_path
from sim.engine.layout import reference_input

__all__ = ["main", "run", "format_report"]

REPO = Path(__file__).resolve().parent.parent
C_DIR = Path(__file__).resolve().parent / "c"
DEFAULT_OUT = Path(__file__).resolve().parent / "urdf_results.json"
FLAGS = ["-O3", "-march=native"]
PINOCCHIO_DEFINES = ["-DNDEBUG", "-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
                     "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
#: The real arms of the scaling table (UR5 to tool0, Panda to panda_link8).
ARMS = ("ur5", "panda")
STATES = 1000


def _log(message: str) -> None:
    print(f"[bench.urdf] {message}", file=sys.stderr, flush=True)


def _pin_prefix() -> Path:
    return Path(distribution("pin").locate_file("cmeel.prefix"))


def _planar(n: int, folder: Path) -> Path:
    """The n-rod planar URDF with revolute joints (Pinocchio gives a continuous joint two
    configuration coordinates, cos and sin, so its q would not be ours)."""
    from derive.planar.urdf import planar_urdf

    text = planar_urdf(n).replace('type="continuous"', 'type="revolute"').replace(
        '<axis xyz="0 -1 0"/>',
        '<axis xyz="0 -1 0"/>\n    <limit effort="1000" velocity="100" lower="-10" upper="10"/>')
    path = folder / f"planar{n}.urdf"
    path.write_text(text)
    return path


def _derive(urdf: Path, out: Path, tip: str | None) -> float:
    cmd = [sys.executable, "-m", "derive", "--urdf", str(urdf), "--out", str(out)]
    if tip:
        cmd += ["--tip", tip]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=REPO)
    return time.perf_counter() - start


def _same_bytes(a: Path, b: Path) -> bool:
    names = sorted(p.name for p in a.iterdir())
    if names != sorted(p.name for p in b.iterdir()):
        return False
    return all((a / n).read_bytes() == (b / n).read_bytes() for n in names)


def _pinocchio_binary(cache: Path) -> Path:
    source = C_DIR / "pinocchio_aba.cpp"
    prefix = _pin_prefix()
    cmd_tail = [*FLAGS, *PINOCCHIO_DEFINES, f"-I{prefix / 'include'}", "-I/usr/include/eigen3"]
    key = hashlib.sha256(source.read_bytes() + " ".join(cmd_tail).encode()
                         + version("pin").encode()).hexdigest()[:16]
    binary = cache / f"pinocchio_aba-{key}"
    if binary.is_file():
        return binary
    if not Path("/usr/include/eigen3/Eigen").is_dir():
        raise RuntimeError("Eigen headers missing: apt-get install libeigen3-dev")
    cache.mkdir(parents=True, exist_ok=True)
    tmp = binary.with_suffix(".tmp")
    _log("building the Pinocchio aba benchmark (g++, a few minutes, cached afterwards)")
    subprocess.run(["g++", *cmd_tail, str(source), "-o", str(tmp), f"-L{prefix / 'lib'}",
                    "-lpinocchio_default", "-lboost_serialization",
                    f"-Wl,-rpath,{prefix / 'lib'}"], check=True, capture_output=True, text=True)
    tmp.rename(binary)
    return binary


def _states(n: int, p: np.ndarray, path: Path) -> np.ndarray:
    rng = np.random.default_rng(0)
    S = np.hstack([rng.uniform(-np.pi, np.pi, (STATES, n)), rng.uniform(-3, 3, (STATES, n)),
                   rng.uniform(-20, 20, (STATES, n))])
    np.concatenate([S.ravel(), p]).tofile(path)
    return S


def _rounds(cmd: list[str]) -> tuple[list[float], float]:
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split()
    return [float(v) for v in out[:-2]], float(out[-1])


def _python_aba(binfile: Path, states: Path, n: int, calls: int) -> tuple[list[float], float]:
    """The fallback when the C++ benchmark cannot be built: Pinocchio's aba through its
    Python binding (so including the binding's call overhead), same states and layout."""
    import pinocchio as pin

    model = pin.Model()
    model.loadFromBinary(str(binfile))
    data = model.createData()
    S = np.fromfile(states)[: STATES * 3 * n].reshape(STATES, 3 * n)
    q, v, tau = (np.ascontiguousarray(S[:, k * n:(k + 1) * n]) for k in range(3))
    out, total = [], 0.0
    for _ in range(3):
        start = time.perf_counter()
        for k in range(calls):
            i = k % STATES
            total += pin.aba(model, data, q[i], v[i], tau[i])[0]
        out.append((time.perf_counter() - start) / calls * 1e9)
    return out, total


def per_call(folder: Path, model, urdf: Path, pin_binary: Path | None, work: Path, rounds: int,
             calls: int) -> dict:
    """ns per call of the generated f and of Pinocchio's aba, alternating, best of each."""
    n = model.n
    frictionless = model.p.copy()
    kinds = model.parameter_kinds
    frictionless[[i for i, k in enumerate(kinds) if k in ("viscous", "coulomb")]] = 0.0
    states = work / f"{folder.name}.states"
    _states(n, frictionless, states)
    exe = work / f"f_{folder.name}"
    subprocess.run(["gcc", *FLAGS, str(C_DIR / "f_per_call.c"), str(folder / f"{folder.name}.c"),
                    "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    binfile = work / f"{folder.name}.pinbin"
    reduced_model(urdf, model.manifest["source"]["locked_joints"]).saveToBinary(str(binfile))
    ours, theirs, sums = [], [], []
    for _ in range(rounds):
        times, total = _rounds([str(exe), str(states), str(STATES), str(n),
                                str(frictionless.size), "3", str(calls)])
        ours += times
        sums.append(total)
        if pin_binary is None:
            times, total = _python_aba(binfile, states, n, max(calls // 20, 1000))
        else:
            times, total = _rounds([str(pin_binary), str(binfile), str(states), str(STATES),
                                    str(n), "3", str(calls)])
        theirs += times
        sums.append(total)
    spread = float(np.ptp(sums) / max(abs(np.mean(sums)), 1e-300))
    return {"f_ns": min(ours), "aba_ns": min(theirs), "ratio": min(ours) / min(theirs),
            "f_ns_rounds": ours, "aba_ns_rounds": theirs, "checksum_relative_spread": spread}


def closed_loop_ns(model, cache: Path) -> dict:
    """ns per RK4 step of the compiled closed loop (ISMC, Case I, 1 s at 0.1 ms), warm."""
    from sim.core.scenarios import paper_cases
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator
    from sim.studies.common.readings import resolve_reading
    from sim.studies.common.runs import design_controller

    settings = SimulationSettings(dt=1e-4, duration=1.0)
    case = paper_cases(model.n)["I"]
    start = time.perf_counter()
    sim = Simulator(model, design_controller("ismc", model, resolve_reading("paper")), settings,
                    cache=cache)
    build = time.perf_counter() - start
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        traj = sim.simulate(case.x0, reference_input(case))
        best = min(best, time.perf_counter() - start)
    return {"ns_per_step": best / settings.steps * 1e9, "build_s": build, "backend": sim.backend,
            "completed": bool(traj.status.completed)}


def run(quick: bool = False) -> dict:
    """Everything in the module docstring; returns the results (JSON-ready)."""
    from sim.core.model import load_model

    work = Path(tempfile.mkdtemp(prefix="armctl-bench-urdf-"))
    cache = Path(os.environ.get("ARMCTL_CACHE", REPO / ".cache" / "engine"))
    bench_cache = REPO / ".cache" / "bench"
    rounds, calls = (2, 20_000) if quick else (5, 200_000)
    try:
        try:
            pin_binary, aba_route = _pinocchio_binary(bench_cache), "C++"
        except (RuntimeError, subprocess.CalledProcessError) as err:
            reason = getattr(err, "stderr", None) or str(err)
            _log(f"Pinocchio's C++ benchmark cannot be built ({reason.strip()[:300]}); timing "
                 "aba through its Python binding instead")
            pin_binary, aba_route = None, f"Python binding (C++ build failed: {reason.strip()[:300]})"
        chains = [(f"planar{n}", _planar(n, work), None, n) for n in range(2, 8)]
        chains += [(name, ROBOTS / REAL_ARMS[name][0], REAL_ARMS[name][1], None) for name in ARMS]
        rows = []
        for name, urdf, tip, _ in chains:
            first, second = work / "a" / name, work / "b" / name
            t1 = _derive(urdf, first, tip)
            t2 = _derive(urdf, second, tip)
            model = load_model(first)
            _log(f"{name}: derived in {t1:.2f} s and {t2:.2f} s")
            row = {"model": name, "n": model.n, "derive_s": [t1, t2],
                   "byte_identical": _same_bytes(first, second),
                   "f_instructions": model.manifest["functions"]["f"]["instructions"]}
            row.update(per_call(first, model, urdf, pin_binary, work, rounds, calls))
            _log(f"{name}: f {row['f_ns']:.0f} ns, aba {row['aba_ns']:.0f} ns")
            if name in ARMS:
                row["accuracy"] = accuracy(model, urdf, states=STATES)
                _log(f"{name}: against Pinocchio {row['accuracy']}")
            row["closed_loop"] = closed_loop_ns(model, cache)
            _log(f"{name}: closed loop {row['closed_loop']['ns_per_step']:.0f} ns/step")
            rows.append(row)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {"rows": rows, "aba_route": aba_route, "states": STATES, "rounds": rounds,
            "calls_per_round": 3 * calls,
            "flags": FLAGS, "pin": version("pin"), "quick": quick}


def format_report(results: dict) -> str:
    lines = ["URDF arms: derive, f per call against Pinocchio's aba (C++), closed loop",
             "model         n  derive (s, 2 runs)  identical  f instr  f (ns)  aba (ns)  f/aba  "
             "RK4 step (ns)",
             "-----------  --  ------------------  ---------  -------  ------  --------  -----  "
             "-------------"]
    for r in results["rows"]:
        lines.append(f"{r['model']:<11}  {r['n']:>2}  {r['derive_s'][0]:>7.2f}, {r['derive_s'][1]:>7.2f}"
                     f"    {str(r['byte_identical']):>9}  {r['f_instructions']:>7}  "
                     f"{r['f_ns']:>6.0f}  {r['aba_ns']:>8.0f}  {r['ratio']:>5.2f}  "
                     f"{r['closed_loop']['ns_per_step']:>13.0f}")
    for r in results["rows"]:
        if "accuracy" in r:
            lines.append(f"{r['model']} against Pinocchio, max relative error over "
                         f"{results['states']} states: "
                         + ", ".join(f"{k} {v:.1e}" for k, v in r["accuracy"].items()))
    lines.append(f"best of {results['rounds']} alternating rounds x 3 of "
                 f"{results['calls_per_round'] // 3} calls over {results['states']} seeded "
                 f"states; {' '.join(results['flags'])}; pin {results['pin']}, aba via "
                 f"{results['aba_route']}; shared machine")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.urdf", description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds and calls")
    parser.add_argument("--out", type=results_path, default=DEFAULT_OUT,
                        help=f"results (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    from bench.published import publish

    start = time.perf_counter()
    results = run(quick=args.quick)
    results["wall_s"] = time.perf_counter() - start
    return publish(args.out, results, format_report(results))


if __name__ == "__main__":
    raise SystemExit(main())

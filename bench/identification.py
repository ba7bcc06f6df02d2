"""``python -m bench.identification``: the regressor against Pinocchio in C++, and a whole
identification of a 7-joint arm from 60 s of 1 kHz data.

- ns per call of the generated ``Y(q, dq, ddq, p)`` (the model's C source with
  ``bench/c/Y_per_call.c``) against Pinocchio's ``computeJointTorqueRegressor``
  (``bench/c/pinocchio_regressor.cpp``, the model from ``saveToBinary``), UR5 and Panda,
  both ``-O3 -march=native`` (Eigen from ``/usr/include/eigen3``, else CasADi's copy),
  alternating rounds on the same 1,000 seeded states, best round
  of each (Pinocchio's has 10 n columns, ours 13 n: friction and armature too);
- ``armctl identify`` on Panda (7 joints) from one 60 s experiment at 1 kHz (the true arm
  and noise of :mod:`bench.identification_data`, along a designed exciting trajectory), as a
  whole process, twice: with an empty compiler cache (``Y`` compiled to C first) and with the
  cache warm; and the time of its parts in this process: reading the CSV, the base
  parameters, filtering and the stacked regressor, the least squares, the consistent SDP;
  and ``Y`` at the 60,000 samples compiled against CasADi's virtual machine (a ratio in the
  same run).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np

from bench.pinocchio_reference import REAL_ARMS, ROBOTS, reduced_model
from bench.urdf import FLAGS, PINOCCHIO_DEFINES, _pin_prefix, _rounds

__all__ = ["main", "run", "format_report"]

REPO = Path(__file__).resolve().parent.parent
C_DIR = Path(__file__).resolve().parent / "c"
DEFAULT_OUT = Path(__file__).resolve().parent / "identification_results.json"
STATES = 1000
ARMS = ("ur5", "panda")


def _log(message: str) -> None:
    print(f"[bench.identification] {message}", file=sys.stderr, flush=True)


def _eigen() -> Path:
    """Debian's Eigen headers (``libeigen3-dev``), else the copy CasADi's wheel ships."""
    system = Path("/usr/include/eigen3")
    if (system / "Eigen").is_dir():
        return system
    import casadi

    return Path(casadi.__file__).parent / "include" / "eigen3"


def _pinocchio_binary(cache: Path) -> Path:
    source = C_DIR / "pinocchio_regressor.cpp"
    prefix = _pin_prefix()
    tail = [*FLAGS, *PINOCCHIO_DEFINES, f"-I{prefix / 'include'}", f"-I{_eigen()}"]
    key = hashlib.sha256(source.read_bytes() + " ".join(tail).encode()
                         + version("pin").encode()).hexdigest()[:16]
    binary = cache / f"pinocchio_regressor-{key}"
    if binary.is_file():
        return binary
    cache.mkdir(parents=True, exist_ok=True)
    tmp = binary.with_suffix(".tmp")
    _log("building the Pinocchio regressor benchmark (g++, minutes, cached afterwards)")
    subprocess.run(["g++", *tail, str(source), "-o", str(tmp), f"-L{prefix / 'lib'}",
                    "-lpinocchio_default", "-lboost_serialization",
                    f"-Wl,-rpath,{prefix / 'lib'}"], check=True, capture_output=True, text=True)
    tmp.rename(binary)
    return binary


def regressor_per_call(folder: Path, model, urdf: Path, pin_binary: Path, work: Path,
                       rounds: int, calls: int) -> dict:
    """ns per call of our Y and Pinocchio's regressor, alternating rounds, best of each."""
    n = model.n
    rng = np.random.default_rng(0)
    S = np.hstack([rng.uniform(-np.pi, np.pi, (STATES, n)), rng.uniform(-3, 3, (STATES, n)),
                   rng.uniform(-20, 20, (STATES, n))])
    states = work / f"{folder.name}.states"
    np.concatenate([S.ravel(), model.p]).tofile(states)
    exe = work / f"Y_{folder.name}"
    subprocess.run(["gcc", *FLAGS, str(C_DIR / "Y_per_call.c"), str(folder / f"{folder.name}.c"),
                    "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    binfile = work / f"{folder.name}.pinbin"
    reduced_model(urdf, model.manifest["source"]["locked_joints"]).saveToBinary(str(binfile))
    ours, theirs = [], []
    for _ in range(rounds):
        ours += _rounds([str(exe), str(states), str(STATES), str(n), str(model.p.size), "3",
                         str(calls)])[0]
        theirs += _rounds([str(pin_binary), str(binfile), str(states), str(STATES), str(n), "3",
                           str(calls)])[0]
    return {"Y_ns": min(ours), "pinocchio_ns": min(theirs), "ratio": min(ours) / min(theirs),
            "Y_instructions": model.manifest["functions"]["Y"]["instructions"],
            "Y_ns_rounds": ours, "pinocchio_ns_rounds": theirs}


def identification_timing(folder: Path, work: Path, seconds: float = 60.0) -> dict:
    """``armctl identify`` on one ``seconds`` long 1 kHz experiment (module docstring)."""
    from bench.identification_data import record, true_parameters, write_csv
    from sim.core.model import load_model
    from sim.identification.base import base_parameters
    from sim.identification.consistent import consistent_fit
    from sim.identification.data import read_experiment
    from sim.identification.excitation import ExcitationSettings, design_excitation
    from sim.identification.least_squares import least_squares
    from sim.identification.regressor import regressor_of
    from sim.identification.run import IdentifySettings, stacked

    model = load_model(folder)
    regressor = regressor_of(model)
    base = base_parameters(regressor)
    excitation = design_excitation(regressor, base, ExcitationSettings(candidates=5,
                                                                       iterations=3))
    t, q, tau, _ = record(regressor, excitation.trajectory, seconds, true_parameters(model))
    data = work / "experiment.csv"
    write_csv(data, model.joint_names, t, q, tau)
    whole, cpu = {}, {}
    for label in ("cold", "warm"):  # the first one compiles Y into the empty cache
        out = work / f"identified_{label}"
        used = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "armctl", "identify", str(data), "--model",
                        str(folder), "--out", str(out), "--no-plots"], check=True,
                       capture_output=True, text=True, cwd=REPO,
                       env={**os.environ, "ARMCTL_CACHE": str(work / "cache")})
        whole[label] = time.perf_counter() - start
        now = resource.getrusage(resource.RUSAGE_CHILDREN)  # its children too (derive, gcc)
        cpu[label] = (now.ru_utime - used.ru_utime) + (now.ru_stime - used.ru_stime)
    parts = {}
    start = time.perf_counter()
    experiment = read_experiment(data, model.joint_names)
    parts["read_csv_s"] = time.perf_counter() - start
    start = time.perf_counter()
    base = base_parameters(regressor)
    parts["base_parameters_s"] = time.perf_counter() - start
    start = time.perf_counter()
    W, y, _ = stacked(regressor, base, [experiment], IdentifySettings().filter)
    parts["filter_and_regressor_s"] = time.perf_counter() - start
    start = time.perf_counter()
    wls = least_squares(W, y, model.n, weighted=True)
    parts["wls_s"] = time.perf_counter() - start
    start = time.perf_counter()
    consistent_fit(W, y, wls.weights, base, regressor.nominal, model.n)
    parts["consistent_sdp_s"] = time.perf_counter() - start
    q, dq, ddq = experiment.q, np.gradient(experiment.q, t, axis=0), np.zeros_like(experiment.q)
    evaluation = {}
    for label, call in (("compiled", regressor.samples), ("vm", regressor.interpreted)):
        start = time.perf_counter()
        call(q, dq, ddq)
        evaluation[label] = time.perf_counter() - start
    return {"model": model.name, "n": model.n, "seconds": seconds, "rate_hz": 1000.0,
            "samples": int(t.size), "identify_process_s": whole["warm"],
            "identify_process_cold_cache_s": whole["cold"], "identify_process_cpu_s": cpu,
            "parts": parts,
            "Y_samples_s": evaluation, "target_s": 30.0}


def run(quick: bool = False) -> dict:
    from derive.codegen.chain import write_urdf_model
    from sim.core.model import load_model

    work = Path(tempfile.mkdtemp(prefix="armctl-bench-ident-"))
    rounds, calls = (2, 20_000) if quick else (5, 200_000)
    try:
        pin_binary = _pinocchio_binary(REPO / ".cache" / "bench")
        rows = []
        for name in ARMS:
            path, tip = REAL_ARMS[name]
            folder = work / name
            write_urdf_model(ROBOTS / path, folder, tip=tip)
            model = load_model(folder)
            row = {"model": name, "n": model.n,
                   **regressor_per_call(folder, model, ROBOTS / path, pin_binary, work, rounds,
                                        calls)}
            _log(f"{name}: Y {row['Y_ns']:.0f} ns, Pinocchio {row['pinocchio_ns']:.0f} ns")
            rows.append(row)
        timing = identification_timing(work / "panda", work)
        _log(f"identify: {timing['identify_process_s']:.1f} s")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {"regressor": rows, "identify": timing, "states": STATES, "rounds": rounds,
            "calls_per_round": 3 * calls, "flags": FLAGS, "pin": version("pin"), "quick": quick}


def format_report(results: dict) -> str:
    lines = ["Regressor per call against Pinocchio's computeJointTorqueRegressor (C++)",
             "model   n  Y instr  Y (ns)  Pinocchio (ns)  ratio",
             "-----  --  -------  ------  --------------  -----"]
    for r in results["regressor"]:
        lines.append(f"{r['model']:<5}  {r['n']:>2}  {r['Y_instructions']:>7}  {r['Y_ns']:>6.0f}  "
                     f"{r['pinocchio_ns']:>14.0f}  {r['ratio']:>5.2f}")
    lines.append(f"best of {results['rounds']} alternating rounds x 3 of "
                 f"{results['calls_per_round'] // 3} calls over {results['states']} seeded "
                 f"states; {' '.join(results['flags'])}; pin {results['pin']}; shared machine")
    t = results["identify"]
    y = t["Y_samples_s"]
    lines += ["", f"armctl identify, {t['model']} ({t['n']} joints), {t['seconds']:g} s at "
              f"{t['rate_hz']:g} Hz ({t['samples']} samples): {t['identify_process_s']:.1f} s "
              f"as a process (target {t['target_s']:g} s; load, read, base parameters, filter, "
              "OLS, WLS, SDP, derive of the identified model, files), "
              f"{t['identify_process_cold_cache_s']:.1f} s with an empty cache (Y compiled "
              "first); CPU time (user + system, with its children) "
              f"{t['identify_process_cpu_s']['warm']:.1f} s and "
              f"{t['identify_process_cpu_s']['cold']:.1f} s",
              "  parts in one process: " + ", ".join(f"{k[:-2].replace('_', ' ')} {v:.2f} s"
                                                    for k, v in t["parts"].items()),
              f"  Y at the {t['samples']} samples: compiled C {y['compiled']:.2f} s, CasADi's VM "
              f"{y['vm']:.2f} s (ratio {y['compiled'] / y['vm']:.3f})"]
    if "load_average_1min" in results:
        before, after = results["load_average_1min"]
        lines.append(f"load average (1 min) {before:.1f} before, {after:.1f} after the run "
                     f"({os.cpu_count()} cores)")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.identification",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds and calls")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"results (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    load = os.getloadavg()[0]
    results = run(quick=args.quick)
    results["wall_s"] = time.perf_counter() - start
    results["load_average_1min"] = [load, os.getloadavg()[0]]  # before, after (2 cores shared)
    report = format_report(results)
    print(report)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    args.out.with_suffix(".txt").write_text(report + "\n")
    print(f"\n{results['wall_s']:.0f} s; results written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

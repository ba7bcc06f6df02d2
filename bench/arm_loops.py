"""``python -m bench.arm_loops``: UR5 and Panda closed loops against Pinocchio and MuJoCo.

Issue 23 item 3 and issue 26 item 3. The same closed loop on each arm (UR5 to ``tool0``,
Panda to ``panda_link8`` with the fingers locked; ``python -m derive --urdf`` from
example-robot-data, friction set to 0 as neither reference has the URDF's), for ISMC and
computed torque as ``design_controller`` designs them per arm, on the arm's Case I (every
joint steps to 0.785 rad from rest), 1 s at dt = 1e-4 s, classical RK4, the torque held over
each step, MSE's and ECI's sums accumulated:

- **armctl**, scalar: :meth:`~sim.engine.simulator.Simulator.run` (``record=False``; every
  measure the study keeps), its compiled library copied and loaded afresh in every round
  (:class:`FreshLibrary`), as each reference is a new process in every round, and beside it
  the one library it first loaded; **armctl, lanes**: the SIMD lanes (``math="fast"``) running
  ``width`` copies of the run in lockstep, per run-step;
- **Pinocchio in C++** (``bench/c/pinocchio_loop.cpp``): the law's inverse dynamics by
  ``rnea``, the plant by ``aba``, or by ``crba`` + ``nonLinearEffects`` + Pinocchio's sparse
  Cholesky; built from the ``pin`` wheel's headers (and Debian's Eigen) as
  ``bench/urdf.py`` builds its ``aba`` timing;
- **MuJoCo** (``bench/c/mujoco_loop.c`` on the C library of the ``mujoco`` wheel): the arm
  from the same URDF (:mod:`bench.mujoco_arm`), the law in C through the C API (``mj_rne``
  for its inverse dynamics), MuJoCo's own RK4 (``mj_RungeKutta``).

Each C/C++ loop is built with ``-O2`` and with ``-O3 -march=native`` and the faster build kept.
Timing: thread CPU time (``clock_gettime(CLOCK_THREAD_CPUTIME_ID)`` inside the C/C++ loop after
one untimed run, ``time.thread_time`` around the engine), best of the interleaved rounds (each
round runs every method once, the order rotating). The machine is shared by other sessions:
only ratios within one run mean anything, and the load average is recorded beside them.
The benchmark pins itself, and so the reference processes it starts, to the one CPU it runs on
(:func:`_one_cpu`), so that both sides of a ratio run on the same CPU: on this 2-vCPU machine
the same loop once took 15 % longer on one vCPU than on the other.

Agreement, on every arm and law: each loop's trajectory against the engine's (max |dq| over
the run, and the relative difference of MSE and ECI); and MuJoCo driven by the engine's own
torques (:func:`bench.mujoco_arm.replay`) against the engine's motion, which must agree to
:data:`REPLAY_TOLERANCE` over the whole second.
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

from bench.published import results_path

__all__ = ["LAWS", "FLAGS", "REPLAY_TOLERANCE", "SCALAR_GOAL", "LANES_GOAL", "law_numbers",
           "spec_vector", "Builds", "FreshLibrary", "measure_arm", "run", "format_report", "main"]

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
C_DIR = HERE / "c"
DEFAULT_OUT = HERE / "arm_loops_results.json"
LAWS = ("ismc", "computed_torque")
FLAGS = {"-O2": ("-O2",), "-O3 -march=native": ("-O3", "-march=native")}
#: The same torques must give the same motion (rad, max over the joints and the run).
REPLAY_TOLERANCE = 1e-8
#: Issue 23's goals: armctl's scalar loop at most this times the faster reference per step,
#: and its lanes at least this many times faster than its scalar loop per run-step (one core).
SCALAR_GOAL, LANES_GOAL = 0.5, 4.0
PINOCCHIO_DEFINES = ("-DNDEBUG", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
                     "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
                     "-DBOOST_FUSION_INVOKE_MAX_ARITY=12")


def _log(message: str) -> None:
    print(f"[bench.arm_loops] {message}", file=sys.stderr, flush=True)


def law_numbers(ctl) -> dict:
    """The law's numbers as the C/C++ loops take them: ``law`` (0 ISMC, 1 computed torque),
    ``zero_start`` and the four gain columns g1..g4 (n,) each (ISMC: alpha1 1/s, alpha2
    1/s^2, delta N m, boundary layer phi rad/s or 0 for sign; computed torque: kp 1/s^2,
    kd 1/s, 0, 0)."""
    n = ctl.n
    column = lambda name: np.asarray(ctl.gains[name], dtype=float).ravel()  # noqa: E731
    if ctl.name == "ismc":
        if ctl.settings.switching_scale != "identity":
            raise NotImplementedError("the C loops switch with delta sign(s), not M delta")
        phi = column("phi") if "phi" in ctl.gains else np.zeros(n)
        return {"law": 0, "zero_start": ctl.settings.surface == "zero-start",
                "g": [column("alpha1"), column("alpha2"), column("delta"), phi]}
    if ctl.name == "computed_torque":
        return {"law": 1, "zero_start": False,
                "g": [column("kp"), column("kd"), np.zeros(n), np.zeros(n)]}
    raise NotImplementedError(f"no C loop for {ctl.name!r}")


def spec_vector(numbers: dict, x0, r, steps: int, dt: float, adr=None) -> np.ndarray:
    """The SPEC.bin doubles of pinocchio_loop.cpp (and, with the qpos addresses ``adr``,
    mujoco_loop.c): ``[n, N, dt, law, zero_start, x0 (2n), r (4n), g1..g4 (n each), adr]``."""
    x0, r = np.asarray(x0, dtype=float).ravel(), np.asarray(r, dtype=float).ravel()
    n = x0.size // 2
    parts = [[n, steps, dt, numbers["law"], float(numbers["zero_start"])], x0, r, *numbers["g"]]
    if adr is not None:
        parts.append(np.asarray(adr, dtype=float))
    return np.concatenate([np.asarray(p, dtype=float).ravel() for p in parts])


def _cached_build(cache: Path, name: str, sources: list[Path], cmd_tail: list[str],
                  extra_key: str, compiler: str) -> Path:
    """``compiler sources cmd_tail`` into ``cache``, named by the SHA-256 of the sources, the
    command and ``extra_key`` (a library's version); an existing build is reused."""
    key = hashlib.sha256(b"".join(s.read_bytes() for s in sources) + " ".join(cmd_tail).encode()
                         + extra_key.encode()).hexdigest()[:16]
    binary = cache / f"{name}-{key}"
    if binary.is_file():
        return binary
    cache.mkdir(parents=True, exist_ok=True)
    tmp = binary.with_name(binary.name + ".tmp")
    subprocess.run([compiler, *map(str, sources), "-o", str(tmp), *cmd_tail], check=True,
                   capture_output=True, text=True)
    tmp.rename(binary)
    return binary


class Builds:
    """The Pinocchio and MuJoCo loops, one binary per flag set of ``flags`` (label: flags;
    default :data:`FLAGS`)."""

    def __init__(self, cache: Path, flags: dict | None = None):
        pin = Path(distribution("pin").locate_file("cmeel.prefix"))
        if not Path("/usr/include/eigen3/Eigen").is_dir():
            raise RuntimeError("Eigen headers missing: apt-get install libeigen3-dev")
        import mujoco

        mj = Path(mujoco.__file__).parent
        mj_lib = sorted(mj.glob("libmujoco.so.*"))
        if not mj_lib:
            raise RuntimeError(f"no libmujoco.so.* in {mj}")
        self.pinocchio, self.mujoco, self.commands = {}, {}, {}
        for label, flags in (FLAGS if flags is None else flags).items():
            tail = [*flags, *PINOCCHIO_DEFINES, f"-I{pin / 'include'}", "-I/usr/include/eigen3",
                    f"-L{pin / 'lib'}", "-lpinocchio_default", "-lboost_serialization",
                    f"-Wl,-rpath,{pin / 'lib'}"]
            _log(f"Pinocchio loop {label} (g++, minutes the first time, cached afterwards)")
            self.pinocchio[label] = _cached_build(cache, "pinocchio_loop",
                                                  [C_DIR / "pinocchio_loop.cpp"], tail,
                                                  version("pin"), "g++")
            self.commands[f"pinocchio {label}"] = " ".join(
                ["g++", "bench/c/pinocchio_loop.cpp", *flags, *PINOCCHIO_DEFINES])
            tail = [*flags, f"-I{mj / 'include'}", f"-L{mj}", f"-l:{mj_lib[-1].name}",
                    f"-Wl,-rpath,{mj}", "-lm"]
            self.mujoco[label] = _cached_build(cache, "mujoco_loop", [C_DIR / "mujoco_loop.c"],
                                               tail, version("mujoco"), "gcc")
            self.commands[f"mujoco {label}"] = " ".join(["gcc", "bench/c/mujoco_loop.c", *flags,
                                                         f"-l:{mj_lib[-1].name}"])


def _parse(stdout: str, n: int) -> dict:
    lines = stdout.split("\n")
    e2 = [float(v) for v in next(line for line in lines if line.startswith("e2")).split()[1:]]
    u2 = [float(v) for v in next(line for line in lines if line.startswith("u2")).split()[1:]]
    times = [float(line) for line in lines if line and line[0].isdigit()]
    return {"ns": times, "e2": np.array(e2), "u2": np.array(u2)}


class FreshLibrary:
    """armctl's scalar loop in a fresh copy of its compiled library at every call, as each
    reference is a fresh process in every round, so that a best round is over as many fresh
    loads on both sides (with one library armctl's rows moved by up to 20 % between runs
    here: docs/baselines.md). Swaps the simulator's compiled backend (a benchmark's liberty;
    the copy computes the same bits)."""

    def __init__(self, sim, work: Path):
        import ctypes

        from sim.engine.backends.compiled import CompiledBackend

        self._sim, self._work, self._count = sim, Path(work), 0
        self._original = sim._backend
        self._library = Path(sim._backend._library._name)
        self._load = lambda path: CompiledBackend(ctypes.CDLL(str(path)),
                                                  f"run_{sim.controller.name}", sim.layout)

    def timed_run(self, inputs: dict, steps: int) -> float:
        """ns per step of one run (thread CPU), from a library copy loaded for it and run
        once untimed first."""
        self._count += 1
        copy = self._work / f"fresh-{self._count}-{self._library.name}"
        shutil.copy(self._library, copy)
        self._sim._backend = self._load(copy)
        self._sim.run(inputs, record=False)  # untimed, as the references' first run
        start = time.thread_time()
        self._sim.run(inputs, record=False)
        return (time.thread_time() - start) / steps * 1e9

    def original_run(self, inputs: dict) -> None:
        """One run in the library the simulator loaded (one placement for every round)."""
        self._sim._backend = self._original
        self._sim.run(inputs, record=False)


#: The armctl scalar loop in the one library it first loaded, every round
ONE_PLACEMENT = "armctl scalar, one placement"


def _one_cpu() -> int | None:
    """Pin this process (and the processes it starts, which inherit it) to the CPU it runs
    on now; that CPU, or None where affinity cannot be set."""
    try:
        cpu = os.sched_getcpu() if hasattr(os, "sched_getcpu") else min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
    except (AttributeError, OSError):
        return None
    return cpu


def _loop(cmd: list[str], n: int, steps: int, out: Path | None = None) -> dict:
    done = subprocess.run(cmd + ([str(out)] if out else []), check=True, capture_output=True,
                          text=True)
    res = _parse(done.stdout, n)
    if out is not None:
        raw = np.fromfile(out)
        res["q"] = raw[: (steps + 1) * n].reshape(steps + 1, n)
        res["u"] = raw[(steps + 1) * n:].reshape(steps, n)
    return res


def _relative(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


def _against_engine(traj, other: dict, n: int, dt: float) -> dict:
    steps = len(traj.u)
    return {"max_abs_dq_rad": float(np.max(np.abs(other["q"] - traj.x[:, :n]))),
            "max_abs_du_Nm": float(np.max(np.abs(other["u"] - traj.u))),
            "mse_relative": _relative(other["e2"] / (steps + 1), traj.metrics.mse),
            "eci_relative": _relative(other["u2"] * dt, traj.metrics.eci)}


def measure_arm(name: str, folder: Path, builds: Builds, work: Path, rounds: int,
                duration: float, dt: float, cache: Path) -> dict:
    """Every law on one arm: agreement, then the interleaved timing (module docstring)."""
    from bench.mujoco_arm import joint_order, mujoco_model, replay, save
    from bench.pinocchio_reference import REAL_ARMS, ROBOTS, frictionless, reduced_model
    from bench.timing import interleaved
    from sim.core.model import load_model
    from sim.core.scenarios import paper_cases
    from sim.engine.batch import lockstep
    from sim.engine.layout import reference_input
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator
    from sim.studies.common.runs import design_controller

    model = frictionless(load_model(folder.name, root=folder.parent))
    n, urdf = model.n, ROBOTS / REAL_ARMS[name][0]
    locked = model.manifest["source"]["locked_joints"]
    pin_model = reduced_model(urdf, locked)
    if list(pin_model.names)[1:] != model.joint_names:
        raise ValueError(f"Pinocchio's joints {list(pin_model.names)[1:]} are not "
                         f"{model.joint_names}")
    pin_bin = work / f"{name}.pinbin"
    pin_model.saveToBinary(str(pin_bin))
    g = dict(zip(model.parameter_names, model.p))["g"]
    mj_model = mujoco_model(urdf, locked, model.joint_names, dt, g)
    mj_bin = save(mj_model, work / f"{name}.mjb")
    adr = joint_order(mj_model, model.joint_names)
    settings = SimulationSettings(dt=dt, duration=duration)
    N = settings.steps
    case = paper_cases(n)["I"]
    out = {"arm": name, "joints": n, "laws": {}}
    for law in LAWS:
        ctl = design_controller(law, model)
        sim = Simulator(model, ctl, settings, cache=cache)
        inputs = sim.prepare(case.x0, reference_input(case))
        numbers = law_numbers(ctl)
        spec = work / f"{name}-{law}.spec"
        spec_vector(numbers, case.x0, reference_input(case), N, dt).tofile(spec)
        mj_spec = work / f"{name}-{law}.mjspec"
        spec_vector(numbers, case.x0, reference_input(case), N, dt, adr).tofile(mj_spec)
        commands = {}
        for label in FLAGS:
            for solver in ("aba", "crba"):
                commands[f"Pinocchio {solver} {label}"] = [str(builds.pinocchio[label]),
                                                           str(pin_bin), str(spec), solver, "1"]
            commands[f"MuJoCo {label}"] = [str(builds.mujoco[label]), str(mj_bin), str(mj_spec),
                                           "1"]
        traj = sim.run(inputs)
        check = {}
        for label, cmd in commands.items():
            if label.endswith(" -O2"):
                check[label[:-4]] = _against_engine(
                    traj, _loop(cmd[:-1] + ["0"], n, N, work / "traj.bin"), n, dt)
        q = replay(mj_model, model.joint_names, case.x0, traj.u)
        check["MuJoCo replaying the engine's torques"] = {
            "max_abs_dq_rad": float(np.max(np.abs(q - traj.x[:, :n]))),
            "tolerance_rad": REPLAY_TOLERANCE}
        check["MuJoCo replaying the engine's torques"]["within"] = bool(
            check["MuJoCo replaying the engine's torques"]["max_abs_dq_rad"] <= REPLAY_TOLERANCE)
        lanes = sim.lanes("fast")
        fresh = FreshLibrary(sim, work)
        tasks = {"armctl scalar": lambda i=inputs, f=fresh: f.timed_run(i, N)}
        if lanes is not None:
            tasks["armctl lanes"] = lambda s=sim, ln=lanes, i=inputs: lockstep(
                [(s, ln, [i] * ln.width)])
        tasks[ONE_PLACEMENT] = lambda i=inputs, f=fresh: f.original_run(i)
        for label, cmd in commands.items():
            tasks[label] = lambda c=cmd: _loop(c, n, N)["ns"][0]
        _log(f"{name} {law}: {len(tasks)} methods x {rounds} rounds")
        timed = interleaved(tasks, rounds, keep=True)
        ns = {"armctl scalar": min(timed["armctl scalar"]["results"]),
              ONE_PLACEMENT: timed[ONE_PLACEMENT]["cpu"].best / N * 1e9}
        if lanes is not None:
            ns["armctl lanes, per run-step"] = (timed["armctl lanes"]["cpu"].best
                                                / (N * lanes.width) * 1e9)
        for label in commands:
            ns[label] = min(timed[label]["results"])
        best = {}
        for method in ("Pinocchio aba", "Pinocchio crba", "MuJoCo"):
            flags = min(FLAGS, key=lambda f: ns[f"{method} {f}"])
            best[method] = {"ns_per_step": ns[f"{method} {flags}"], "flags": flags}
        fastest = min(best, key=lambda m: best[m]["ns_per_step"])
        row = {"ns_per_step": ns, "best": best, "fastest_reference": fastest,
               "scalar_vs_fastest": ns["armctl scalar"] / best[fastest]["ns_per_step"],
               "agreement": check, "step_instructions": sim.step.n_instructions(),
               "gains": {k: [list(map(float, v)) for v in numbers["g"]] if k == "g" else v
                         for k, v in numbers.items()}}
        row["scalar_verdict"] = "PASS" if row["scalar_vs_fastest"] <= SCALAR_GOAL else "FAIL"
        if lanes is not None:
            row.update(width=lanes.width,
                       lanes_vs_scalar=ns["armctl scalar"] / ns["armctl lanes, per run-step"],
                       lanes_vs_fastest=ns["armctl lanes, per run-step"]
                       / best[fastest]["ns_per_step"])
            row["lanes_verdict"] = "PASS" if row["lanes_vs_scalar"] >= LANES_GOAL else "FAIL"
        out["laws"][law] = row
        _log(f"{name} {law}: " + ", ".join(f"{k} {v:.0f}" for k, v in ns.items()))
    return out


def run(arms=("ur5", "panda"), rounds: int = 5, duration: float = 1.0, dt: float = 1e-4) -> dict:
    """Everything in the module docstring; returns the results (JSON-ready)."""
    from bench.targets.large_arms import derive_urdf_arms

    load_before = os.getloadavg()
    work = Path(tempfile.mkdtemp(prefix="armctl-bench-arm-loops-"))
    affinity = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    try:
        builds = Builds(REPO / ".cache" / "bench")
        folders = derive_urdf_arms(work)
        cpu = _one_cpu()  # after the builds and derivations, which use every core
        rows = [measure_arm(name, folders[name], builds, work, rounds, duration, dt,
                            work / "cache") for name in arms]
    finally:
        if affinity is not None:
            os.sched_setaffinity(0, affinity)
        shutil.rmtree(work, ignore_errors=True)
    return {"arms": rows, "rounds": rounds, "duration_s": duration, "dt": dt,
            "case": "I (every joint steps to 0.785 rad from rest)",
            "clock": "thread CPU time, best round", "pinned_cpu": cpu,
            "commands": builds.commands,
            "pin": version("pin"), "mujoco": version("mujoco"),
            "perf_instructions": _perf_note(),
            "load_average": {"before": list(load_before), "after": list(os.getloadavg())},
            "cpu_count": os.cpu_count()}


def _perf_note() -> str:
    """Whether ``perf stat -e instructions:u`` counts here (it does not in most VMs)."""
    if shutil.which("perf") is None:
        return "perf not installed"
    done = subprocess.run(["perf", "stat", "-x,", "-e", "instructions:u", "true"],
                          capture_output=True, text=True)
    first = (done.stderr.strip().splitlines() or [""])[-1]
    if done.returncode != 0 or first.startswith("<not"):
        return f"perf cannot count instructions here ({first or done.returncode})"
    return "available"


def format_report(res: dict) -> str:
    lines = ["UR5 and Panda closed loops: armctl against Pinocchio (C++) and MuJoCo (C API), "
             "ns per RK4 step, thread CPU time, best round",
             f"Case {res['case']}, {res['duration_s']:g} s at dt = {res['dt']:g} s, "
             f"{res['rounds']} interleaved rounds, load average "
             f"{res['load_average']['before'][0]:.2f} before, "
             f"{res['load_average']['after'][0]:.2f} after, {res['cpu_count']} cores"
             + ("" if res.get("pinned_cpu") is None
                else f"; every method on CPU {res['pinned_cpu']} (pinned)"),
             "arm    law              armctl  lanes/run (W)  Pin. aba  Pin. crba   MuJoCo  "
             "scalar/fastest  lanes x  instr.",
             "-----  ---------------  ------  -------------  --------  ---------  -------  "
             "--------------  -------  ------"]
    for arm in res["arms"]:
        for law, r in arm["laws"].items():
            ns, b = r["ns_per_step"], r["best"]
            lanes = (f"{ns['armctl lanes, per run-step']:.0f} ({r['width']})" if "width" in r
                     else "-")
            lines.append(f"{arm['arm']:<5}  {law:<15}  {ns['armctl scalar']:>6.0f}  {lanes:>13}  "
                         f"{b['Pinocchio aba']['ns_per_step']:>8.0f}  "
                         f"{b['Pinocchio crba']['ns_per_step']:>9.0f}  "
                         f"{b['MuJoCo']['ns_per_step']:>7.0f}  "
                         f"{r['scalar_vs_fastest']:>13.2f}x  "
                         f"{r.get('lanes_vs_scalar', float('nan')):>6.2f}x  "
                         f"{r['step_instructions']:>6}")
    lines.append(f"goals (issue 23): armctl scalar <= {SCALAR_GOAL:g}x the fastest reference; "
                 f"lanes >= {LANES_GOAL:g}x armctl scalar per run-step: " + "; ".join(
                     f"{a['arm']} {law} {r['scalar_verdict']}, {r.get('lanes_verdict', '-')}"
                     for a in res["arms"] for law, r in a["laws"].items()))
    lines.append("each reference at the faster of -O2 and -O3 -march=native: " + "; ".join(
        f"{a['arm']} {law}: " + ", ".join(f"{m} {v['flags']}" for m, v in r["best"].items())
        for a in res["arms"] for law, r in a["laws"].items()))
    lines.append("scalar/fastest: armctl's scalar loop over the fastest reference; lanes x: "
                 "armctl's scalar over its lanes per run-step (one core); instr.: CasADi "
                 f"instructions of the generated step; hardware counts: {res['perf_instructions']}")
    lines.append("armctl: its library loaded afresh in every round, as each reference is a new "
                 "process in every round; in the one library it first loaded, every round: "
                 + "; ".join(f"{a['arm']} {law} {r['ns_per_step'][ONE_PLACEMENT]:.0f}"
                             for a in res["arms"] for law, r in a["laws"].items()
                             if ONE_PLACEMENT in r["ns_per_step"]))
    for a in res["arms"]:
        for law, r in a["laws"].items():
            ag = r["agreement"]
            rep = ag["MuJoCo replaying the engine's torques"]
            loops = ", ".join(f"{k} {v['max_abs_dq_rad']:.1e}" for k, v in ag.items()
                              if "replaying" not in k)
            lines.append(f"{a['arm']} {law}: max |dq| against armctl, rad: {loops}; MuJoCo under "
                         f"armctl's torques {rep['max_abs_dq_rad']:.1e} (tolerance "
                         f"{rep['tolerance_rad']:g}: "
                         f"{'within' if rep['within'] else 'NOT within'})")
    lines.append(f"pin {res['pin']}, mujoco {res['mujoco']}; shared machine: ratios of this run "
                 "only")
    return "\n".join(lines)


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog or "python -m bench.arm_loops",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="0.1 s runs, 2 rounds (smoke run)")
    parser.add_argument("--out", type=results_path, default=DEFAULT_OUT,
                        help=f"results JSON, and .txt beside it (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    from bench.published import publish

    start = time.perf_counter()
    res = run(**({"rounds": 2, "duration": 0.1} if args.quick else {}))
    res["wall_s"] = time.perf_counter() - start
    return publish(args.out, res, format_report(res))


if __name__ == "__main__":
    raise SystemExit(main())

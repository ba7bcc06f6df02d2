"""The benchmark's measurement sequence, in one process; returns every number as a dict.

Order: engine cold (empty cache), engine warm (same cache) interleaved with
the hand-written C loop and the engine-step diagnostic, agreement and
roundoff sensitivity, the VM path, the NumPy loop, SciPy and python-control
(short horizons, scaled), horizon scaling, the Monte Carlo batch, peak RSS in
a fresh interpreter and, last, ``sim.compare`` as whole processes.
"""
from __future__ import annotations

import shutil
import sys
import tempfile
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from bench import agreement
from bench.baselines.c_loop import CLoop
from bench.baselines.laws import ClosedLoop
from bench.study import Study, load_study
from bench.timing import Repeats, Stopwatch

__all__ = ["Options", "options_for", "run_benchmark"]


@dataclass(frozen=True)
class Options:
    """What to run and for how long (s)."""

    quick: bool = False
    dt: float = 1e-4
    duration: float = 10.0            # the nine-run study
    rounds: int = 5                   # interleaved repeats of engine warm / C / kernel
    numpy_duration: float = 10.0
    slow_duration: float = 0.2        # SciPy and python-control
    skip_slow: bool = False
    scaling_durations: tuple = (1.0, 10.0, 100.0)
    scaling_repeats: int = 3
    batch_runs: int = 1000
    compare: bool = True
    compare_timeout: float = 900.0


def options_for(quick: bool, skip_slow: bool, compare: bool = True) -> Options:
    """Full benchmark, or with ``quick`` a smoke run on short horizons."""
    opts = Options(skip_slow=skip_slow, compare=compare)
    if quick:
        opts = replace(opts, quick=True, duration=1.0, rounds=3, numpy_duration=0.2,
                       slow_duration=0.02, scaling_durations=(0.1, 1.0, 10.0),
                       scaling_repeats=2, batch_runs=100)
    return opts


def _log(message: str) -> None:
    print(f"[bench] {message}", file=sys.stderr, flush=True)


def _steps(duration: float, dt: float) -> int:
    return int(round(duration / dt))


def _study_row(method: str, seconds: float, steps_run: int, steps_full: int, runs: int,
               note: str = "", setup_s: float | None = None) -> dict:
    """A table row: study seconds scaled to the full horizon when the run was shorter."""
    scaled = steps_run < steps_full
    factor = steps_full / steps_run
    return {"method": method, "horizon_s": None, "steps_per_run": steps_run,
            "measured_s": seconds, "study_s": seconds * factor if scaled else seconds,
            "scaled_from_steps": steps_run if scaled else None,
            "ns_per_step": seconds / (runs * steps_run) * 1e9, "note": note, "setup_s": setup_s}


def _time_engine_cold(study: Study, settings, cache: Path) -> dict:
    from bench.engine_setup import setup_engine

    sims, setup = setup_engine(study, settings, cache=cache)
    runs = {}
    for run in study.runs:
        with Stopwatch() as sw:
            sims[run.controller].simulate(run.x0, run.r)
        runs[run.label] = sw.seconds
    setup_s = sum(v["design_s"] + v["construct_s"] for v in setup.values())
    return {"setup": setup, "setup_s": setup_s, "runs": runs,
            "total_s": setup_s + sum(runs.values())}


def _rounds(study: Study, sims: dict, c_loop: CLoop, kernels: dict, dt: float, steps: int,
            rounds: int) -> dict:
    """Interleaved, repeated runs; keeps the last trajectory of each method per run."""
    times = {m: {r.label: Repeats() for r in study.runs} for m in ("engine", "c", "kernel")}
    last = {m: {} for m in times}
    for _ in range(rounds):
        for run in study.runs:
            with Stopwatch() as sw:
                traj = sims[run.controller].simulate(run.x0, run.r)
            times["engine"][run.label].add(sw.seconds)
            last["engine"][run.label] = traj
            law = study.law(run)
            with Stopwatch() as sw:
                x, u, _ = c_loop.simulate(law, run.x0, run.r, study.model.p, dt, steps)
            times["c"][run.label].add(sw.seconds)
            last["c"][run.label] = (x, u)
            if run.controller in kernels:
                z0 = np.concatenate([[0.0], ClosedLoop(law, run.r, study.model.p)
                                     .initial_state(run.x0)])
                with Stopwatch() as sw:
                    xk, uk = kernels[run.controller].simulate(z0, study.model.p, run.r, steps)
                times["kernel"][run.label].add(sw.seconds)
                last["kernel"][run.label] = (xk, uk)
    return {"times": times, "last": last}


def _best_total(per_run: dict) -> float:
    return sum(rep.best for rep in per_run.values())


def _agree_all(study: Study, engine: dict, others: dict, t: np.ndarray) -> dict:
    per_run = {}
    for run in study.runs:
        if run.label not in others:
            continue
        eng = engine[run.label]
        x, u = others[run.label][:2]
        m = min(len(x), len(t))
        per_run[run.label] = agreement.compare_q(t[:m], eng.x, x, eng.u, u)
    return {"summary": agreement.summarise(per_run), "runs": per_run}


def _sensitivity(study: Study, c_loop: CLoop, engine: dict, dt: float, steps: int,
                 t: np.ndarray, eps: float = 1e-15) -> dict:
    """C runs with q1(0) moved by ``eps`` rad against the engine: roundoff's reach."""
    per_run = {}
    for run in study.runs:
        x0 = np.array(run.x0, dtype=float)
        x0[0] += eps
        x, u, _ = c_loop.simulate(study.law(run), x0, run.r, study.model.p, dt, steps)
        eng = engine[run.label]
        per_run[run.label] = agreement.compare_q(t, eng.x, x, eng.u, u)
    return {"perturbation_rad": eps, "summary": agreement.summarise(per_run), "runs": per_run}


def _xi_check(study: Study, c_loop: CLoop, engine: dict, sims: dict, dt: float,
              steps: int) -> tuple[dict, dict]:
    """Controller states of C against the engine (row 0, the initial state, separately),
    and the switching margins ``min |s_k|`` of the runs (from C's bitwise-equal states)."""
    from bench.switching import switching_margin

    xi_out, margins = {}, {}
    for run in study.runs:
        x, _, xi = c_loop.simulate(study.law(run), run.x0, run.r, study.model.p, dt, steps,
                                   with_xi=True)
        eng = engine[run.label].xi
        f = sims[run.controller].function
        xi_out[run.label] = {
            "max_abs_dxi_rows_1_to_N": float(np.abs(xi[1:] - eng[1:]).max()),
            "row0_equal": bool(np.array_equal(xi[0], eng[0])),
            "z0_entries_written_by_engine": int(f.sparsity_out(0).nnz()),
            "z0_entries": int(f.sparsity_out(0).numel()),
        }
        margin = switching_margin(study.law(run), x, xi, run.r, dt)
        if margin is not None:
            margins[run.label] = margin
    return xi_out, margins


def _baseline(study: Study, simulate, duration: float, dt: float, label: str) -> dict:
    steps = _steps(duration, dt)
    outputs, times = {}, {}
    for run in study.runs:
        with Stopwatch() as sw:
            result = simulate(study.law(run), run.x0, run.r, study.model.p, dt, steps)
        times[run.label] = sw.seconds
        outputs[run.label] = result
        _log(f"{label} {run.label}: {sw.seconds:.2f} s for {steps} steps")
    return {"steps": steps, "times": times, "outputs": outputs}


def run_benchmark(opts: Options) -> dict:
    """Run everything ``opts`` asks for; returns the results (JSON-ready)."""
    from sim.engine.settings import SimulationSettings

    from bench.baselines.engine_step import EngineStepLoop
    from bench.baselines.numpy_loop import simulate_numpy
    from bench.batch import engine_batch
    from bench.compare_cli import time_compare
    from bench.engine_setup import setup_engine
    from bench.peak_rss import measure
    from bench.scaling import engine_scaling

    dt = opts.dt
    settings = SimulationSettings(dt=dt, duration=opts.duration)
    N = settings.steps
    tmp = Path(tempfile.mkdtemp(prefix="armctl-bench-"))
    cache = tmp / "cache"
    res: dict = {"options": asdict(opts), "steps_per_run": N, "rows": []}
    rows = res["rows"]
    c_loop, kernels = None, {}
    try:
        study = load_study()
        n_runs = len(study.runs)
        t = np.arange(N + 1) * dt

        _log(f"engine cold: {n_runs} runs of {opts.duration:g} s, empty cache {cache}")
        cold = _time_engine_cold(study, settings, cache)
        res["engine_cold"] = cold

        _log("engine warm setup (cache hit) and C compile")
        sims, warm_setup = setup_engine(study, settings, cache=cache)
        warm_setup_s = sum(v["design_s"] + v["construct_s"] for v in warm_setup.values())
        c_loop = CLoop()
        kernel_info = {}
        for name, ctl in study.controllers.items():
            try:
                with Stopwatch() as sw:
                    kernels[name] = EngineStepLoop(study.model, ctl, dt)
                kernel_info[name] = {"build_s": sw.seconds,
                                     "instructions": kernels[name].instructions}
            except (NotImplementedError, RuntimeError, OSError) as exc:
                kernel_info[name] = {"error": str(exc)}

        _log(f"{opts.rounds} interleaved rounds: engine warm, hand-written C, engine step kernel")
        first_round = {}
        for run in study.runs:  # the first runs right after the warm setup
            with Stopwatch() as sw:
                sims[run.controller].simulate(run.x0, run.r)
            first_round[run.label] = sw.seconds
        rounds = _rounds(study, sims, c_loop, kernels, dt, N, opts.rounds)
        times, last = rounds["times"], rounds["last"]
        engine_traj = last["engine"]
        res["engine_warm"] = {"setup": warm_setup, "setup_s": warm_setup_s,
                              "first_runs": first_round,
                              "runs": {k: v.as_dict() for k, v in times["engine"].items()}}
        res["c_loop"] = {"compile_s": c_loop.compile_seconds, "command": c_loop.command,
                         "runs": {k: v.as_dict() for k, v in times["c"].items()}}
        res["engine_step_kernel"] = {"build": kernel_info,
                                     "runs": {k: v.as_dict() for k, v in times["kernel"].items()
                                              if v.seconds}}

        eng_s = _best_total(times["engine"])
        c_s = _best_total(times["c"])
        rows.append(_study_row("engine warm (runs only)", eng_s, N, N, n_runs,
                               "compiled library loaded from cache; best of rounds"))
        rows.append(_study_row("engine warm (setup + runs)", warm_setup_s + sum(first_round.values()),
                               N, N, n_runs, "design + build_step + cache load + first runs"))
        rows.append(_study_row("engine cold (compile + runs)", cold["total_s"], N, N, n_runs,
                               "empty cache: graph, C generation, gcc, load"))
        if all(name in kernels for name in study.controllers):
            rows.append(_study_row("engine step kernel in C loop", _best_total(times["kernel"]),
                                   N, N, n_runs, "diagnostic: CasADi step in a ctypes-driven C loop"))
        rows.append(_study_row("hand-written C", c_s, N, N, n_runs,
                               f"gcc -O3 via ctypes; compile {c_loop.compile_seconds:.2f} s"))

        _log("agreement of C, the step kernel and roundoff sensitivity")
        agree = {"tolerance_rad": agreement.TOLERANCE}
        agree["hand-written C"] = _agree_all(study, engine_traj, last["c"], t)
        if last["kernel"]:
            agree["engine step kernel"] = _agree_all(study, engine_traj, last["kernel"], t)
        agree["C, q1(0) + 1e-15 rad"] = _sensitivity(study, c_loop, engine_traj, dt, N, t)
        res["xi_check"], res["switching_margin"] = _xi_check(study, c_loop, engine_traj, sims,
                                                             dt, N)

        _log("engine VM path")
        vm_sims, vm_setup = setup_engine(study, settings, backend="vm")
        vm_runs, vm_out = {}, {}
        for run in study.runs:
            with Stopwatch() as sw:
                traj = vm_sims[run.controller].simulate(run.x0, run.r)
            vm_runs[run.label] = sw.seconds
            vm_out[run.label] = (traj.x, traj.u)
        del vm_sims
        vm_setup_s = sum(v["design_s"] + v["construct_s"] for v in vm_setup.values())
        res["engine_vm"] = {"setup": vm_setup, "setup_s": vm_setup_s, "runs": vm_runs}
        rows.append(_study_row("engine VM (runs only)", sum(vm_runs.values()), N, N, n_runs,
                               f"CasADi virtual machine; graph build {vm_setup_s:.1f} s"))
        agree["engine VM"] = _agree_all(study, engine_traj, vm_out, t)
        del vm_out

        _log(f"NumPy loop over {opts.numpy_duration:g} s per run")
        base = _baseline(study, simulate_numpy, opts.numpy_duration, dt, "numpy")
        rows.append(_study_row("NumPy loop", sum(base["times"].values()), base["steps"], N, n_runs,
                               "Python loop, NumPy arithmetic"))
        agree["NumPy loop"] = _agree_all(study, engine_traj, base["outputs"], t)
        res["numpy_loop"] = {"steps": base["steps"], "runs": base["times"]}
        del base

        if not opts.skip_slow:
            from bench.baselines import python_control, scipy_ivp

            _log(f"SciPy solve_ivp over {opts.slow_duration:g} s per run")
            base = _baseline(study, scipy_ivp.simulate_scipy, opts.slow_duration, dt, "scipy")
            rows.append(_study_row("SciPy solve_ivp RK45", sum(base["times"].values()),
                                   base["steps"], N, n_runs, "per-interval, max_step = dt"))
            agree["SciPy solve_ivp"] = _agree_all(study, engine_traj, base["outputs"], t)
            nfev = {k: int(v[2]) for k, v in base["outputs"].items()}
            res["scipy"] = {"steps": base["steps"], "runs": base["times"], "nfev": nfev,
                            "options": {**scipy_ivp.SOLVER_OPTIONS, "max_step": dt}}

            _log(f"python-control over {opts.slow_duration:g} s per run")
            base = _baseline(study, python_control.simulate_python_control, opts.slow_duration,
                             dt, "python-control")
            rows.append(_study_row("python-control nlsys", sum(base["times"].values()),
                                   base["steps"], N, n_runs, "input_output_response per interval"))
            agree["python-control"] = _agree_all(study, engine_traj, base["outputs"], t)
            res["python_control"] = {"steps": base["steps"], "runs": base["times"],
                                     "options": {**python_control.SOLVER_OPTIONS,
                                                 "max_step": dt}}
            del base
        res["agreement"] = agree

        _log(f"scaling over {opts.scaling_durations} s")
        res["scaling"] = engine_scaling(study, opts.scaling_durations, dt, cache,
                                        repeats=opts.scaling_repeats)

        _log(f"batch of {opts.batch_runs} runs")
        res["batch"] = engine_batch(study, sims["ismc"], opts.batch_runs)
        del sims, engine_traj, last, rounds

        _log("peak RSS of one run in a fresh interpreter")
        res["peak_rss"] = measure(cache, opts.duration, dt)

        if opts.compare:
            _log("python -m sim.compare, cold then warm")
            extra = [] if not opts.quick else ["--duration", repr(opts.duration)]
            res["sim_compare"] = time_compare(tmp, opts.compare_timeout, extra)
        else:
            res["sim_compare"] = {"status": "skipped: --skip-compare"}
    finally:
        if c_loop is not None:
            c_loop.close()
        for kernel in kernels.values():
            kernel.close()
        shutil.rmtree(tmp, ignore_errors=True)
    for row in rows:
        row["horizon_s"] = row["steps_per_run"] * dt
    return res

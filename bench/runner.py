"""The benchmark's measurement sequence, in one process; returns every number as a dict.

Order: the kernel against the best scalar C (which also picks the C's flags for the rest),
the whole job (``sim.compare`` processes at two horizons with the C in the same rounds),
``armctl compare`` with its figures (cold and warm) and ``armctl report``,
``--help``, the gravity floor, batches in SIMD lanes against the C, the large arms, the
tools users compare with, and last the long runs of ``sim.robustness`` and ``sim.tune``.
Every section runs with one engine cache of its own (``ARMCTL_CACHE`` for this process and
its children), removed at the end; a section that fails records its error and the others run.
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
import traceback
from dataclasses import asdict, dataclass, replace
from pathlib import Path

__all__ = ["Options", "options_for", "run_benchmark"]


@dataclass(frozen=True)
class Options:
    """What to run, for how long (s) and how many interleaved rounds."""

    quick: bool = False
    dt: float = 1e-4
    kernel_duration: float = 10.0
    kernel_rounds: int = 5
    kernel_pairs: int = 12
    compare_durations: tuple = (10.0, 40.0)
    compare_rounds: int = 4
    figures_rounds: int = 3
    figures_args: tuple = ()
    help_rounds: int = 10
    floor_duration: float = 10.0
    floor_rounds: int = 5
    lanes_duration: float = 10.0
    lanes_rounds: int = 3
    arms_duration: float = 1.0
    arms_rounds: int = 3
    context_horizons: tuple = (("engine, CasADi VM (no compiler)", 1.0), ("NumPy RK4 loop", 0.1),
                               ("SciPy solve_ivp RK45", 0.02),
                               ("python-control input_output_response", 0.02))
    long: bool = True
    robustness_args: tuple = ()
    tune_args: tuple = ()
    batch_threads_duration: float = 1.0
    arms: tuple = ()


def options_for(quick: bool, long: bool = True, arms=()) -> Options:
    """The full benchmark, or with ``quick`` a smoke run of every section on short horizons."""
    opts = Options(long=long, arms=tuple(str(a) for a in arms))
    if quick:
        opts = replace(opts, quick=True, kernel_duration=0.5, kernel_rounds=2, kernel_pairs=4,
                       compare_durations=(0.5, 2.0), compare_rounds=2, help_rounds=3,
                       figures_rounds=1, figures_args=("--duration", "0.5"),
                       floor_duration=1.0, floor_rounds=2, lanes_duration=0.5, lanes_rounds=1,
                       arms_duration=0.1, arms_rounds=1,
                       context_horizons=(("engine, CasADi VM (no compiler)", 0.05),
                                         ("NumPy RK4 loop", 0.005), ("SciPy solve_ivp RK45", 0.002),
                                         ("python-control input_output_response", 0.002)),
                       robustness_args=("--samples", "16", "--duration", "0.2", "--phi", "0.01"),
                       tune_args=("--maxiter", "2", "--popsize", "2", "--duration", "0.2",
                                  "--samples", "4"),
                       batch_threads_duration=0.05)
    return opts


def _log(message: str) -> None:
    print(f"[bench] {message}", file=sys.stderr, flush=True)


def _section(results: dict, key: str, message: str, work) -> None:
    _log(message)
    try:
        results[key] = work()
    except Exception:  # a failed section is reported as such; the others still run
        results[key] = {"error": traceback.format_exc()[-4000:]}
        _log(f"{key} FAILED:\n{results[key]['error']}")


def run_benchmark(opts: Options) -> dict:
    """Run every section ``opts`` asks for; returns the results (JSON-ready)."""
    from bench.study import load_study
    from bench.targets import (
        consequences,
        context,
        kernel,
        lanes,
        large_arms,
        whole_job,
        with_figures,
    )
    from sim.engine.settings import SimulationSettings

    tmp = Path(tempfile.mkdtemp(prefix="armctl-bench-"))
    cache = tmp / "cache"
    saved = os.environ.get("ARMCTL_CACHE")
    os.environ["ARMCTL_CACHE"] = str(cache)
    res: dict = {"options": asdict(opts)}
    try:
        study = load_study()
        dt = opts.dt
        settings = SimulationSettings(dt=dt, duration=opts.kernel_duration)
        _section(res, "kernel", f"kernel: ISMC, 3 cases of {opts.kernel_duration:g} s, "
                 f"{opts.kernel_rounds} rounds (engine, C flag study, measures)",
                 lambda: kernel.kernel_benchmark(study, settings, opts.kernel_rounds, cache,
                                                 pairs=opts.kernel_pairs))
        flags = ("-O3",)
        if "best_flags" in res["kernel"]:
            from bench.baselines.c_loop import FLAG_SETS

            flags = FLAG_SETS[res["kernel"]["best_flags"]]
        res["c_flags"] = " ".join(flags)
        _section(res, "whole_job", f"sim.compare at {opts.compare_durations} s with the C, "
                 f"{opts.compare_rounds} rounds",
                 lambda: whole_job.whole_job_benchmark(study, opts.compare_durations,
                                                       opts.compare_rounds, cache, flags, dt, tmp))
        _section(res, "with_figures", "armctl compare with figures, cold and warm, and "
                 f"armctl report, {opts.figures_rounds} rounds",
                 lambda: with_figures.figures_benchmark(opts.figures_rounds, tmp,
                                                        opts.figures_args))
        _section(res, "help", "python -m sim.compare --help",
                 lambda: whole_job.help_benchmark(opts.help_rounds))
        _section(res, "gravity_floor", "gravity floor",
                 lambda: whole_job.gravity_floor_benchmark(study, opts.floor_duration,
                                                           opts.floor_rounds, dt))
        _section(res, "lanes", f"robustness workload in lanes and in C, {opts.lanes_duration:g} s, "
                 f"{opts.lanes_rounds} rounds",
                 lambda: lanes.lanes_benchmark(opts.lanes_duration, None, opts.lanes_rounds, flags,
                                               dt))
        _section(res, "large_arms", "large arms",
                 lambda: large_arms.large_arms_benchmark(opts.arms_duration, opts.arms_rounds,
                                                         opts.arms, cache, tmp))
        _section(res, "context", "NumPy, SciPy, python-control (short horizons)",
                 lambda: context.context_benchmark(study, dict(opts.context_horizons), dt, cache))
        if opts.long:
            _section(res, "robustness", "python -m sim.robustness: --threads 2, 1, --scheduler",
                     lambda: consequences.robustness_benchmark(cache, list(opts.robustness_args),
                                                                     work=tmp))
            _section(res, "tune", "python -m sim.tune",
                     lambda: consequences.tune_benchmark(cache, list(opts.tune_args), tmp))
            _section(res, "batch_threads", "run_batch with 1 and 2 threads (the tuner's batches)",
                     lambda: consequences.run_batch_threads(opts.batch_threads_duration, 64))
        else:
            res["robustness"] = res["tune"] = res["batch_threads"] = {"skipped": "--skip-long"}
    finally:
        if saved is None:
            os.environ.pop("ARMCTL_CACHE", None)
        else:
            os.environ["ARMCTL_CACHE"] = saved
        shutil.rmtree(tmp, ignore_errors=True)
    return res

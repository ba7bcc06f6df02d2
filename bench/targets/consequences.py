"""What a user waits for (issue 14, target 4): the robustness study and the tuner, whole
processes at their defaults, and whether their results depend on how the work is spread.

- ``python -m sim.robustness --no-plots`` (defaults: 1,000 samples x 3 cases x 3 controllers
  and the boundary-layer sweep) with ``--threads 2`` (the default), timed; then with
  ``--threads 1`` and with ``--scheduler`` on a real ``dask scheduler`` / ``dask worker``
  pair on loopback (two worker processes, one thread each). ``robustness.json``'s samples,
  runs, table and sweep must be the same to the last bit.
- ``python -m sim.tune --no-plots`` (defaults), timed. It has no ``--threads`` or
  ``--scheduler``; its batches go through :func:`sim.engine.batch.run_batch`, whose threads are
  checked here instead: one generation's worth of runs with 1 and 2 threads, bit for bit.

Each command first runs once on a tiny horizon with the same engine cache, so that the timed
run loads every library (compiling is a first-use cost, reported as the warm-up).
"""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.timing import time_process
from sim.engine.layout import reference_input

__all__ = ["robustness_benchmark", "tune_benchmark", "run_batch_threads", "dask_pair",
           "SAME_KEYS", "run_steps"]

#: The parts of robustness.json that must not depend on threads or a scheduler.
SAME_KEYS = ("samples", "runs", "table", "phi_sweep")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class dask_pair:
    """``with dask_pair(env) as address:`` a ``dask scheduler`` and ``dask worker`` (2
    processes x 1 thread) on loopback, stopped (by their process ids) on exit."""

    def __init__(self, env: dict, workers: int = 2, timeout: float = 120):
        self.env, self.workers, self.timeout = {**os.environ, **env}, workers, timeout
        self.procs: list[subprocess.Popen] = []

    def __enter__(self) -> str:
        dask = str(Path(sys.executable).parent / "dask")
        address = f"tcp://127.0.0.1:{_free_port()}"
        port = address.rsplit(":", 1)[1]
        quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=self.env,
                     start_new_session=True)
        self.procs.append(subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port",
                                            port, "--no-dashboard"], **quiet))
        self.procs.append(subprocess.Popen([dask, "worker", address, "--nworkers",
                                            str(self.workers), "--nthreads", "1",
                                            "--no-dashboard"], **quiet))
        from dask.distributed import Client

        deadline = time.monotonic() + self.timeout
        while True:
            try:
                with Client(address, timeout=10) as client:
                    client.wait_for_workers(self.workers, timeout=max(1, deadline - time.monotonic()))
                return address
            except (OSError, TimeoutError):
                if time.monotonic() > deadline:
                    self.__exit__()
                    raise RuntimeError(f"no dask scheduler with {self.workers} workers at "
                                       f"{address} after {self.timeout:g} s")
                time.sleep(1)

    def __exit__(self, *exc):
        for proc in reversed(self.procs):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)   # the worker's nanny and its children
        for proc in self.procs:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        self.procs = []
        return False


def _robustness(out: Path, extra: list[str], env: dict) -> dict:
    cmd = [sys.executable, "-m", "sim.robustness", "--no-plots", "--quiet", "--out", str(out),
           *extra]
    result = time_process(cmd, env)
    result["command"] = "python -m sim.robustness --no-plots " + " ".join(extra)
    path = out / "robustness.json"
    if result["returncode"] == 0 and path.exists():
        data = json.loads(path.read_text())
        result["same"] = {key: data.get(key) for key in SAME_KEYS}
        result["reported_s"] = data.get("seconds")
        result.update(run_steps(data))
    return result


def run_steps(data: dict) -> dict:
    """``{"runs", "run_steps"}`` a robustness.json simulated: every Monte Carlo run and every
    run of the boundary-layer sweep (one per case for each phi of each law), each counted at
    the full horizon (a diverged run stops earlier: an upper bound on the work)."""
    config = data.get("config", {})
    steps = int(round(config.get("duration", 0) / config.get("dt", 1)))
    monte_carlo = sum(len(per_case) for per_law in data.get("runs", {}).values()
                      for per_case in per_law.values())
    sweep = sum(len(rows) for rows in data.get("phi_sweep", {}).values()) * len(config.get("cases", []))
    return {"runs": monte_carlo + sweep, "monte_carlo_runs": monte_carlo, "sweep_runs": sweep,
            "run_steps": (monte_carlo + sweep) * steps}


def robustness_benchmark(cache: Path, extra: list[str] | None = None, *,
                         modes=("threads 2", "threads 1", "scheduler"),
                         work: Path | None = None) -> dict:
    """Time the study with ``--threads 2``, rerun it the other ways, compare the results.

    ``extra`` arguments (e.g. ``--samples 16 --duration 0.5`` in a quick run) go to every run.
    """
    extra = list(extra or [])
    env = {"ARMCTL_CACHE": str(cache)}
    work = Path(tempfile.mkdtemp(prefix="armctl-bench-robustness-", dir=work))
    warm = _robustness(work / "warm-up", ["--samples", "1", "--duration", "0.01"], env)
    warm.pop("same", None)
    runs = {}
    for mode in modes:
        if mode == "scheduler":
            try:
                with dask_pair(env) as address:
                    runs[mode] = _robustness(work / "scheduler", [*extra, "--scheduler", address], env)
            except (RuntimeError, OSError) as err:
                runs[mode] = {"returncode": None, "error": str(err)}
        else:
            runs[mode] = _robustness(work / mode.replace(" ", ""),
                                     [*extra, "--threads", mode.split()[1]], env)
    reference = runs[modes[0]].get("same")
    equal = {mode: (reference is not None and r.get("same") == reference)
             for mode, r in runs.items() if mode != modes[0]}
    for r in runs.values():
        r.pop("same", None)
    return {"arguments": extra, "warm_up": warm, "runs": runs, "bitwise_equal_to_threads_2": equal}


def tune_benchmark(cache: Path, extra: list[str] | None = None, work: Path | None = None) -> dict:
    """``python -m sim.tune --no-plots`` (defaults unless ``extra``), timed after a warm-up."""
    extra = list(extra or [])
    env = {"ARMCTL_CACHE": str(cache)}
    work = Path(tempfile.mkdtemp(prefix="armctl-bench-tune-", dir=work))

    def tune(out, args):
        cmd = [sys.executable, "-m", "sim.tune", "--no-plots", "--quiet", "--out", str(out), *args]
        result = time_process(cmd, env)
        result["command"] = "python -m sim.tune --no-plots " + " ".join(args)
        path = out / "tune.json"
        if result["returncode"] == 0 and path.exists():
            data = json.loads(path.read_text())
            result.update(evaluations=data.get("evaluations"), reported_s=data.get("seconds"))
        return result

    warm = tune(work / "warm-up", ["--maxiter", "1", "--popsize", "1", "--duration", "0.01",
                                   "--samples", "1"])
    return {"arguments": extra, "warm_up": warm, "run": tune(work / "run", extra)}


def run_batch_threads(duration: float, candidates: int, cache=None) -> dict:
    """One tuning generation (``candidates`` OISMC gain vectors x the three cases) through
    :func:`sim.engine.batch.run_batch` with 1 and with 2 threads: equal to the last bit?"""
    import numpy as np

    from bench.agreement import metrics_vector
    from sim.core.model import load_model
    from sim.engine.batch import run_batch
    from sim.engine.settings import SimulationSettings
    from sim.studies.common.readings import resolve_reading
    from sim.studies.tuning.run import OISMCTuningProblem

    problem = OISMCTuningProblem(load_model("arm2"), resolve_reading("paper"),
                                 SimulationSettings(dt=1e-4, duration=duration))
    rng = np.random.default_rng(0)
    lows, highs = np.array(problem.bounds).T
    X = rng.uniform(lows, highs, size=(candidates, lows.size))
    sim = problem.simulator
    runs = [sim.prepare(sc.x0, reference_input(sc), theta=problem.gains(x))
            for x in X for sc in problem.cases]
    one, two = (run_batch(sim, runs, threads=t) for t in (1, 2))
    equal = all(np.array_equal(metrics_vector(a), metrics_vector(b), equal_nan=True)
                for a, b in zip(one, two))
    return {"runs": len(runs), "duration_s": duration, "bitwise_equal": bool(equal)}

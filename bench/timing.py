"""Timing helpers and a description of the machine the numbers come from.

The machine is shared with other sessions, so every comparison in the benchmark is a ratio
of two things timed in the same run, in interleaved rounds (each round runs every method
once, in an order that rotates from round to round), and each method's number is the best
(minimum) of its rounds: the least disturbed repeat. In-process work is timed in the
thread's CPU time (``time.thread_time``), which does not count the time the thread waits for
a core another process holds; whole processes in wall time, with their CPU time beside.
"""
from __future__ import annotations

import os
import platform
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["Stopwatch", "Repeats", "interleaved", "quartiles", "paired", "time_process",
           "machine_info"]


class Stopwatch:
    """``with Stopwatch() as sw: ...`` then ``sw.seconds`` (wall) and ``sw.cpu`` (this
    thread's CPU seconds)."""

    def __enter__(self):
        self._start, self._cpu = time.perf_counter(), time.thread_time()
        self.seconds = self.cpu = float("nan")
        return self

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self._start
        self.cpu = time.thread_time() - self._cpu
        return False


@dataclass
class Repeats:
    """Times of repeated runs of one thing (s)."""

    seconds: list = field(default_factory=list)

    def add(self, seconds: float) -> None:
        self.seconds.append(float(seconds))

    @property
    def best(self) -> float:
        """The minimum: the least disturbed repeat."""
        return min(self.seconds)

    @property
    def median(self) -> float:
        s = sorted(self.seconds)
        mid = len(s) // 2
        return s[mid] if len(s) % 2 else 0.5 * (s[mid - 1] + s[mid])

    def as_dict(self) -> dict:
        return {"best": self.best, "median": self.median, "repeats": list(self.seconds)}


def interleaved(tasks: dict[str, Callable[[], object]], rounds: int, *,
                keep: bool = False) -> dict[str, dict]:
    """Run every task once per round, the order rotating by one each round; returns
    ``{name: {"cpu": Repeats, "wall": Repeats, "results": [per round], "last": the last}}``
    (CPU of this thread; ``results`` only with ``keep``, e.g. for tasks that run a process
    and return its times)."""
    names = list(tasks)
    out = {name: {"cpu": Repeats(), "wall": Repeats(), "results": [], "last": None}
           for name in names}
    for r in range(rounds):
        shift = r % len(names)
        for name in names[shift:] + names[:shift]:
            with Stopwatch() as sw:
                result = tasks[name]()
            out[name]["cpu"].add(sw.cpu)
            out[name]["wall"].add(sw.seconds)
            if keep:
                out[name]["results"].append(result)
            out[name]["last"] = result
    return out


def quartiles(values) -> dict:
    """``{"median", "q1", "q3"}`` of a list of numbers (all three the value for one)."""
    import statistics

    values = list(values)
    q1, _, q3 = statistics.quantiles(values, n=4, method="inclusive") if len(values) > 1 \
        else values * 3
    return {"median": statistics.median(values), "q1": q1, "q3": q3}


def paired(a: Callable[[int], object], b: Callable[[int], object], pairs: int) -> dict:
    """``a(i)`` and ``b(i)`` timed back to back (CPU of this thread) for ``i = 0 .. pairs - 1``,
    which one goes first alternating: the quartiles of the per-pair differences ``a - b`` (s)
    and ratios ``a / b``. A burst of load from another process then hits one pair, not one
    side, which makes this more robust than comparing two minima when the effect is small."""
    diffs, ratios = [], []
    for i in range(pairs):
        times = {}
        for name, task in ((("a", a), ("b", b)) if i % 2 == 0 else (("b", b), ("a", a))):
            with Stopwatch() as sw:
                task(i)
            times[name] = sw.cpu
        diffs.append(times["a"] - times["b"])
        ratios.append(times["a"] / times["b"])
    return {"pairs": pairs, "difference": quartiles(diffs), "ratio": quartiles(ratios),
            "differences": diffs, "ratios": ratios}


def time_process(cmd: list[str], env: dict | None = None, timeout: float = 3600,
                 cwd=None) -> dict:
    """Wall and CPU (user + system, the process and its children) seconds of one command, and
    the 1-minute load average of the machine when it ended."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                              env=None if env is None else {**os.environ, **env}, cwd=cwd)
    except subprocess.TimeoutExpired:
        return {"wall": None, "cpu": None, "returncode": None,
                "error": f"timed out after {timeout:g} s"}
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    out = {"wall": wall, "cpu": cpu, "returncode": done.returncode,
           "load_average_after": os.getloadavg()[0]}
    if done.returncode != 0:
        out["error"] = (done.stderr or done.stdout).strip()[-2000:]
    return out


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _gcc_version(compiler: str = "gcc") -> str:
    import shutil

    path = shutil.which(compiler)
    if path is None:
        return "not found"
    out = subprocess.run([path, "--version"], capture_output=True, text=True).stdout
    return out.splitlines()[0] if out else "unknown"


def machine_info() -> dict:
    """Platform, CPU, core count, load and the versions of Python and the numeric stack."""
    import casadi
    import numpy
    import scipy

    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "load_average": load,
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "casadi": casadi.__version__,
        "scipy": scipy.__version__,
        "gcc": _gcc_version(),
    }

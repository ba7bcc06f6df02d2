"""Timing helpers and a description of the machine the numbers come from.

Timings on a shared 2-core machine are noisy: every comparison in the
benchmark takes the best (minimum) of several repeats, and the methods being
compared are interleaved within one process, so that a slow period affects
both sides of a ratio.
"""
from __future__ import annotations

import os
import platform
import sys
import time
from dataclasses import dataclass, field

__all__ = ["Stopwatch", "Repeats", "machine_info"]


class Stopwatch:
    """``with Stopwatch() as sw: ...`` then ``sw.seconds`` (wall time, ``perf_counter``)."""

    def __enter__(self):
        self._start = time.perf_counter()
        self.seconds = float("nan")
        return self

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self._start
        return False


@dataclass
class Repeats:
    """Wall times of repeated runs of one thing.

    Attributes
    ----------
    seconds : list of float
        One entry per repeat.
    """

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
    import subprocess

    path = shutil.which(compiler)
    if path is None:
        return "not found"
    out = subprocess.run([path, "--version"], capture_output=True, text=True).stdout
    return out.splitlines()[0] if out else "unknown"


def machine_info() -> dict:
    """Platform, CPU, core count and the versions of Python and the numeric stack."""
    import casadi
    import numpy
    import scipy

    try:
        import control
        control_version = control.__version__
    except ImportError:  # pragma: no cover - a dependency of sim
        control_version = None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "implementation": platform.python_implementation(),
        "numpy": numpy.__version__,
        "casadi": casadi.__version__,
        "scipy": scipy.__version__,
        "control": control_version,
        "gcc": _gcc_version(),
    }

"""The main command as a user runs it (issue 23, item 1): ``armctl compare`` with its figures,
the Case I animation and the report page, and ``armctl report DIR``.

Whole processes, each timed in wall time (per machine: the figures are drawn in a second
process while the animation is drawn) with their CPU time beside (user + system of every
thread and child process, per core):

- **cold**: the first run with an empty engine cache (``ARMCTL_CACHE``): the closed loops
  are compiled;
- **warm, new folder**: the cache filled, ``--out`` a folder that does not exist, so every
  figure and the animation are drawn;
- **warm, its own folder**: ``--out`` the folder the previous run wrote, whose drawings are
  current and are copied in (:mod:`sim.studies.paper.drawn`);
- **report**: ``armctl report DIR`` on that folder, every drawing current.

The warm ones alternate in ``rounds`` rounds and keep their best.
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from bench.timing import interleaved, time_process

__all__ = ["figures_benchmark", "COLD", "WARM_NEW", "WARM_OWN", "REPORT"]

COLD, WARM_NEW, WARM_OWN, REPORT = ("cold", "warm, new folder", "warm, its own folder", "report")


def _compare(out: Path) -> list[str]:
    return [sys.executable, "-m", "armctl", "compare", "--quiet", "--out", str(out)]


def figures_benchmark(rounds: int, work: Path | None = None, extra: tuple = ()) -> dict:
    """Time the four commands above; ``extra`` arguments go to every ``compare`` (a quick
    run's shorter horizon)."""
    work = Path(tempfile.mkdtemp(prefix="armctl-bench-figures-", dir=work))
    env = {"ARMCTL_CACHE": str(work / "cache")}
    extra = list(extra)
    cold = time_process(_compare(work / "cold") + extra, env)
    own = work / "own"
    first = time_process(_compare(own) + extra, env)  # the folder the later runs find
    counter = iter(range(10 ** 6))
    tasks = {
        WARM_NEW: lambda: time_process(_compare(work / f"new{next(counter)}") + extra, env),
        WARM_OWN: lambda: time_process(_compare(own) + extra, env),
        REPORT: lambda: time_process([sys.executable, "-m", "armctl", "report", str(own),
                                      "--quiet"], env),
    }
    timed = interleaved(tasks, rounds, keep=True)
    out = {"rounds": rounds, "arguments": extra, COLD: cold, "first in its folder": first}
    for name, t in timed.items():
        done = [r for r in t["results"] if r.get("returncode") == 0]
        best = min(done, key=lambda r: r["wall"]) if done else t["last"]
        out[name] = {**best, "walls": [r.get("wall") for r in t["results"]],
                     "cpus": [r.get("cpu") for r in t["results"]]}
    out["failed"] = [r.get("error", "") for r in [cold, first, *(
        r for t in timed.values() for r in t["results"])] if r.get("returncode") != 0]
    return out

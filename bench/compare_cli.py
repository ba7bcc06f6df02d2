"""Whole-process wall time of ``python -m sim.compare --no-plots --out DIR``.

Cold: a fresh, empty ``ARMCTL_CACHE``, so every horizon function is compiled.
Warm: the same command again with that cache. Each run writes into its own
temporary output folder. If ``sim.compare`` is not importable (it is being
written alongside), the measurement is skipped and says so.
"""
from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from bench.timing import Stopwatch

__all__ = ["compare_available", "time_compare"]

SKIPPED = "skipped: sim.compare not available"


def compare_available() -> bool:
    """Whether ``sim.compare`` can be found by this interpreter."""
    try:
        return importlib.util.find_spec("sim.compare") is not None
    except (ImportError, ValueError):
        return False


def _run(cache: Path, out: Path, timeout: float, extra: list) -> dict:
    cmd = [sys.executable, "-m", "sim.compare", "--no-plots", "--out", str(out), *extra]
    env = {**os.environ, "ARMCTL_CACHE": str(cache)}
    with Stopwatch() as sw:
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
        except subprocess.TimeoutExpired:
            return {"seconds": None, "returncode": None, "error": f"timed out after {timeout} s"}
    result = {"seconds": sw.seconds, "returncode": proc.returncode,
              "command": "python -m sim.compare --no-plots --out <tmpdir> " + " ".join(extra)}
    if proc.returncode != 0:
        result["error"] = (proc.stderr or proc.stdout).strip()[-2000:]
    return result


def time_compare(workdir: Path, timeout: float = 900, extra=()) -> dict:
    """Cold then warm wall time of ``sim.compare`` (``extra`` arguments appended).

    Returns ``{"status": "skipped: ..."}`` when the module does not exist.
    """
    if not compare_available():
        return {"status": SKIPPED}
    workdir = Path(workdir)
    cache = Path(tempfile.mkdtemp(prefix="compare-cache-", dir=workdir))
    cold = _run(cache, Path(tempfile.mkdtemp(prefix="compare-cold-", dir=workdir)), timeout,
                list(extra))
    warm = _run(cache, Path(tempfile.mkdtemp(prefix="compare-warm-", dir=workdir)), timeout,
                list(extra))
    ok = cold.get("returncode") == 0 and warm.get("returncode") == 0
    return {"status": "ok" if ok else "failed", "cold": cold, "warm": warm}

"""Write and read a study's results: ``results.json`` and one ``.npz`` per run, atomically.

Layout of ``DIR``::

    results.json                     config, runs, paper, claims, closest readings
    trajectories/<case>_<ctl>.npz    t (N+1), q (N+1, n), dq (N+1, n), q_ref (N+1, n), u (N, n)

Runs of a variant other than ``paper`` are stored as ``<case>_<ctl>_<variant>.npz``.
Every file is written to a temporary name and renamed, so readers never see half a file.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from sim.study import RunResult

__all__ = ["trajectory_name", "write_trajectory", "run_record", "write_json", "read_results"]


def trajectory_name(result: RunResult) -> str:
    suffix = "" if result.variant == "paper" else f"_{result.variant}"
    return f"trajectories/{result.case}_{result.controller}{suffix}.npz"


def _atomic(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_trajectory(out: Path, result: RunResult) -> str:
    """Save the run's arrays (see module docstring); returns the relative file name."""
    name = trajectory_name(result)
    traj = result.trajectory
    _atomic(Path(out) / name, lambda h: np.savez(h, t=traj.t, q=traj.q, dq=traj.dq,
                                                 q_ref=result.q_ref, u=traj.u))
    return name


def run_record(result: RunResult, trajectory: str | None) -> dict:
    """The ``runs[]`` entry of results.json for one run."""
    return {"case": result.case, "controller": result.controller, "variant": result.variant,
            "backend": result.backend, "mse": result.mse, "eci": result.eci,
            "eci_total": result.eci_total, "step": result.step, "trajectory": trajectory,
            "error": result.error}


def _clean(value):
    """NaN/inf to None, NumPy scalars to Python, recursively (strict JSON)."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path: Path, data: dict) -> None:
    """Strict JSON (no NaN), sorted keys, written atomically."""
    text = json.dumps(_clean(data), indent=1, sort_keys=True, allow_nan=False) + "\n"
    _atomic(Path(path), lambda h: h.write(text.encode()))


def read_results(path: Path) -> dict:
    return json.loads(Path(path).read_text())

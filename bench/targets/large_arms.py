"""Large arms (issue 14, target 5): the engine's scalar and batch cost per step for the 6-
and 7-joint URDF arms, beside the 2-link arm.

HOOK: the URDF arms come from ``python -m derive --urdf`` (another branch). Where that is
not available (``derive.chain`` has no ``urdf`` module, or the ``example-robot-data`` package
with the UR5 and Panda descriptions is not installed), the target reports
``not measured: no URDF model`` with the reason, and only the committed models are measured;
``python -m bench --arm FOLDER`` adds any generated model folder. Each arm runs ISMC on its
Case I (1 s at 0.1 ms, ``record=False``): one run in the scalar engine, and W runs in the
SIMD lanes (``math="fast"``), in interleaved rounds, thread CPU time, best round.
"""
from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
from importlib.metadata import PackageNotFoundError
from pathlib import Path

from bench.timing import interleaved
from sim.engine.layout import reference_input

__all__ = ["URDF_ARMS", "urdf_unavailable", "derive_urdf_arms", "measure_arm",
           "large_arms_benchmark"]

#: The 6- and 7-joint arms of :data:`bench.pinocchio_reference.REAL_ARMS` measured here.
URDF_ARMS = ("ur5", "panda")
NOT_MEASURED = "not measured: no URDF model"


def _arms() -> tuple[Path, dict]:
    """``(robots folder, {name: (URDF below it, --tip)})``; raises PackageNotFoundError
    without example-robot-data (bench.pinocchio_reference locates it on import)."""
    from bench.pinocchio_reference import REAL_ARMS, ROBOTS

    return ROBOTS, {name: REAL_ARMS[name] for name in URDF_ARMS}


def urdf_unavailable() -> str | None:
    """Why URDF arms cannot be derived here, or None if they can."""
    if importlib.util.find_spec("derive.chain.urdf") is None:
        return "python -m derive has no --urdf (derive/chain/urdf.py is not in this tree)"
    try:
        folder, arms = _arms()
    except (PackageNotFoundError, ImportError):
        return "the example-robot-data package (UR5, Panda descriptions) is not installed"
    missing = [name for name, (urdf, _) in arms.items() if not (folder / urdf).exists()]
    if missing:
        return f"example-robot-data has no URDF for {missing}"
    return None


def derive_urdf_arms(work: Path) -> dict[str, Path]:
    """Each of :data:`URDF_ARMS` derived by ``python -m derive --urdf`` into ``work/<name>``."""
    (folder, arms), out = _arms(), {}
    for name, (urdf, tip) in arms.items():
        target = Path(work) / name
        subprocess.run([sys.executable, "-m", "derive", "--urdf", str(folder / urdf), "--tip", tip,
                        "--out", str(target)], check=True, capture_output=True, text=True)
        out[name] = target
    return out


def measure_arm(folder: Path | None, name: str, duration: float, rounds: int, cache=None) -> dict:
    """ISMC on Case I of the model in ``folder`` (or the committed model ``name``)."""
    from sim.core.model import load_model
    from sim.core.scenarios import paper_cases
    from sim.engine.batch import lockstep
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator
    from sim.studies.common.runs import design_controller

    model = load_model(name) if folder is None else load_model(folder.name, root=folder.parent)
    settings = SimulationSettings(dt=1e-4, duration=duration)
    sim = Simulator(model, design_controller("ismc", model), settings, cache=cache)
    case = paper_cases(model.n)["I"]
    inputs = sim.prepare(case.x0, reference_input(case))
    lanes = sim.lanes("fast")
    tasks = {"scalar": lambda: sim.run(inputs, record=False)}
    if lanes is not None:
        tasks["lanes"] = lambda: lockstep([(sim, lanes, [inputs] * lanes.width)])
    timed = interleaved(tasks, rounds)
    N = settings.steps
    row = {"arm": name, "joints": model.n, "step_instructions": sim.step.n_instructions(),
           "scalar_ns_per_step": timed["scalar"]["cpu"].best / N * 1e9}
    if lanes is not None:
        row.update(width=lanes.width,
                   lanes_ns_per_run_step=timed["lanes"]["cpu"].best / (N * lanes.width) * 1e9)
    return row


def large_arms_benchmark(duration: float, rounds: int, arms=(), cache=None,
                         work: Path | None = None) -> dict:
    """The committed arm2 and every URDF arm (derived here when possible, plus ``arms``:
    generated model folders); ``status`` says whether a URDF arm was measured."""
    rows = [measure_arm(None, "arm2", duration, rounds, cache)]
    reason = urdf_unavailable()
    folders = {Path(a).name: Path(a) for a in arms}
    if reason is None:
        folders.update(derive_urdf_arms(Path(tempfile.mkdtemp(prefix="armctl-bench-urdf-",
                                                                dir=work))))
    for name, folder in folders.items():
        try:
            rows.append(measure_arm(folder, name, duration, rounds, cache))
        except Exception as err:  # one arm that fails is reported; the others are measured
            rows.append({"arm": name, "error": f"{type(err).__name__}: {err}"})
    measured_urdf = reason is None and any("error" not in r for r in rows[1:])
    return {"status": "measured" if measured_urdf else f"{NOT_MEASURED} ({reason})"
            if reason else NOT_MEASURED, "rows": rows, "duration_s": duration}

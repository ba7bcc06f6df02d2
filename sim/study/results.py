"""A study's results: ``results.json`` and one ``.npz`` per run, written atomically.

Layout of ``DIR``::

    results.json                     config, runs, paper, claims, closest readings
    trajectories/<case>_<ctl>.npz    t (N+1), q (N+1, n), dq (N+1, n), q_ref (N+1, n), u (N, n)
                                     and what the run was (see :func:`write_trajectory`)

Runs of a variant other than ``paper`` are stored as ``<case>_<ctl>_<variant>.npz``.

Long runs stream to disk while they are simulated: a :class:`TrajectoryFile` is a sink of
:meth:`sim.engine.simulator.Simulator.simulate` that appends every chunk of kept samples to
one raw file per array in a temporary folder beside the target (memory for one chunk only);
:meth:`TrajectoryFile.close` assembles the ``.npz`` (uncompressed members, the layout
``numpy.savez`` writes) and moves it into place with one rename, and
:meth:`TrajectoryFile.discard` removes it without a trace. Arrays: ``t`` (M,), ``q``, ``dq``,
``q_ref`` (M, n), ``u`` (M', n) with ``u[j]`` held on ``[t[j], t[j] + dt)``, with
``with_command`` also ``u_cmd`` (M', n), the torques the law commanded before saturation and
delay, and :func:`trajectory_about`.
"""
from __future__ import annotations

import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from armctl.base.npz import NpzError, read_npz
from armctl.base.tape import TAPE_KEYS, TapeError, function_from_tape, tape_of
from sim.core.outputs import atomic_path, atomic_write
from sim.core.scenarios import paper_cases
from sim.study.claims import evaluate_claims
from sim.study.gravity_floor import gravity_reference_eci
from sim.study.paper import distance_to_paper, paper_tables
from sim.study.runner import RunResult

__all__ = ["trajectory_name", "trajectory_about", "write_trajectory", "read_trajectory",
           "trajectory_path",
           "StoredRun", "run_record", "study_results", "TrajectoryFile", "trajectory_bytes"]


def trajectory_name(case: str, controller: str, variant: str) -> str:
    """``trajectories/<case>_<ctl>[_<variant>].npz``, relative to the results folder."""
    suffix = "" if variant == "paper" else f"_{variant}"
    return f"trajectories/{case}_{controller}{suffix}.npz"


def trajectory_about(case: str, controller: str, variant: str, model) -> dict:
    """What a trajectory file says of its run: ``case``, ``controller``, ``variant``,
    ``model`` (its name), ``parameter_names`` and ``p`` (their values), and the model's
    generated forward kinematics ``points(q, p) -> (3, n+1)`` as its tape, the arrays
    ``points.ops``, ``points.consts``, ... of :mod:`armctl.base.tape` (numbers only, never
    code), so that the run can be drawn without the model's folder (:func:`read_trajectory`)."""
    tape = tape_of(model.functions["points"])
    text = {"case": case, "controller": controller, "variant": variant, "model": model.name}
    return {"p": model.p, "parameter_names": np.array(model.parameter_names),
            **{f"points.{k}": tape[k] for k in TAPE_KEYS},
            **{k: np.str_(v) for k, v in text.items()}}


def write_trajectory(out: Path, result: RunResult, model) -> str:
    """Save a run kept in memory into ``out`` (see module docstring; the arrays in s, rad,
    rad/s, N m with ``u[k]`` held on ``[t[k], t[k+1])``, and :func:`trajectory_about`);
    returns the relative file name. Long runs stream to disk instead
    (:class:`TrajectoryFile`)."""
    name = trajectory_name(result.case, result.controller, result.variant)
    traj = result.trajectory
    about = trajectory_about(result.case, result.controller, result.variant, model)
    atomic_write(Path(out) / name, lambda h: np.savez(
        h, t=traj.t, q=traj.q, dq=traj.dq, q_ref=result.q_ref, u=traj.u, **about))
    return name


def trajectory_path(out: Path, name) -> Path:
    """The file ``name`` that ``results.json`` in ``out`` names for a run, which must be a
    relative path inside ``out/trajectories`` (ValueError otherwise: a results file is data
    and may not point anywhere else)."""
    out = Path(out)
    if not isinstance(name, str) or not name.startswith("trajectories/") \
            or Path(name).is_absolute() or ".." in Path(name).parts or "\0" in name:
        raise ValueError(f"{out / 'results.json'}: a run's trajectory {str(name)[:80]!r} is not "
                         "a file under trajectories/ of its folder")
    path = out / name
    if path.is_symlink() or not path.resolve().is_relative_to((out / "trajectories").resolve()):
        raise ValueError(f"{out / 'results.json'}: a run's trajectory {name!r} leads outside "
                         f"{out / 'trajectories'}")
    return path


@dataclass(frozen=True)
class StoredRun:
    """A trajectory file read back: the run's angles and how to draw its arm.

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample times (s).
    q, q_ref : ndarray (N+1, n)
        Joint angles and their references (rad).
    p : ndarray
        The model's parameters, named by ``parameter_names``.
    points : casadi.Function
        ``points(q, p) -> P (3, n+1)``: the drawn chain in world coordinates (m).
    case, controller, variant, model : str
        What ran.
    """

    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    p: np.ndarray
    parameter_names: tuple
    points: ca.Function
    case: str
    controller: str
    variant: str
    model: str


def read_trajectory(path: Path) -> StoredRun:
    """Read a file of :func:`write_trajectory`; ValueError names the file and what it lacks.

    The file is data: its arrays are read with :func:`armctl.base.npz.read_npz`'s limits and
    without pickles, and the drawing's forward kinematics is rebuilt from its tape by
    arithmetic only (:func:`armctl.base.tape.function_from_tape`); nothing in it can load
    or run code.
    """
    path = Path(path)
    try:
        stored = read_npz(path)
    except NpzError as err:
        raise ValueError(f"{path}: not a trajectory file ({err})") from None
    needed = ["t", "q", "q_ref", "p", "parameter_names", "case", "controller", "variant",
              "model"]
    missing = [k for k in needed if k not in stored]
    if any(f"points.{k}" not in stored for k in TAPE_KEYS):
        missing.append("points.* (the tape of its forward kinematics)")
    if missing:
        raise ValueError(f"{path}: not an armctl trajectory with its model, missing {missing} "
                         "(an older armctl wrote it: run the study again)")
    t, q, q_ref = stored["t"], stored["q"], stored["q_ref"]
    if t.ndim != 1 or q.ndim != 2 or q.shape[0] != t.size or q_ref.shape != q.shape:
        raise ValueError(f"{path}: t {t.shape}, q {q.shape} and q_ref {q_ref.shape} must be "
                         "(N+1,), (N+1, n), (N+1, n)")
    try:
        points = function_from_tape("points", {k: stored[f"points.{k}"] for k in TAPE_KEYS},
                                    ["q", "p"], ["P"], where=f"{path} (points)")
    except TapeError as err:
        raise ValueError(str(err)) from None
    p = np.asarray(stored["p"], dtype=float).ravel() if stored["p"].dtype.kind == "f" else None
    if p is None or points.size1_in(1) != p.size:
        raise ValueError(f"{path}: 'p' must hold the {points.size1_in(1)} numbers 'points' takes")
    if points.size1_in(0) != q.shape[1] or points.size1_out(0) != 3:
        raise ValueError(f"{path}: 'points' takes {points.size1_in(0)} angles and gives "
                         f"{points.size1_out(0)} coordinates; the run has {q.shape[1]} joints")
    text = {k: str(stored[k]) for k in ("case", "controller", "variant", "model")}
    return StoredRun(t=t, q=q, q_ref=q_ref, p=p, points=points,
                     parameter_names=tuple(str(s) for s in stored["parameter_names"]), **text)


def run_record(result: RunResult, trajectory: str | None) -> dict:
    """The ``runs[]`` entry of results.json for one run."""
    return {"case": result.case, "controller": result.controller, "variant": result.variant,
            "backend": result.backend, **result.metrics.record(), "trajectory": trajectory,
            "error": result.error}


def study_results(model, settings, variants, cases, controllers, records, backends, *,
                  hardware=None, save_every: int = 1) -> dict:
    """The whole ``results.json`` of a ``sim.compare`` run: config, runs, the paper's
    tables, claims, distances to the paper and the gravity energy along the references.

    The paper's tables, and distances to them, are given for the 2-link arm only.
    """
    import casadi as ca

    two_links = model.n == 2
    primary = variants[0]
    scenarios = paper_cases(model.n, sine_start=primary.sine_start)
    return {
        "config": {"model": model.name, "joints": model.n,
                   "parameters": dict(zip(model.parameter_names, model.p.tolist())),
                   "cases": cases, "controllers": controllers,
                   "variants": {v.name: v.description for v in variants},
                   "dt": settings.dt, "duration": settings.duration, "steps": settings.steps,
                   "divergence_bound": settings.divergence_bound,
                   "integrator": "RK4 at the control step, zero-order hold on u",
                   "hardware": {"source": "ideal" if hardware is None else hardware.source,
                                **({} if hardware is None else hardware.as_dict())},
                   "save_every": save_every,
                   "backend": backends,
                   "versions": {"casadi": ca.__version__, "numpy": np.__version__},
                   "units": {"time": "s", "angle": "rad", "mse": "rad^2", "eci": "N^2 m^2 s",
                             "overshoot": "%", "undershoot": "%"}},
        "runs": records,
        "paper": paper_tables() if two_links else None,
        "claims": [c for v in variants
                   for c in evaluate_claims(records, v.name, horizon=settings.duration, dt=settings.dt)],
        "closest_reading": {ctl: {v.name: distance_to_paper(records, ctl, v.name, dt=settings.dt,
                                                            horizon=settings.duration)
                                  for v in variants}
                            for ctl in controllers} if two_links else {},
        "gravity_reference_eci": {primary.name: {c: gravity_reference_eci(model, scenarios[c], settings)
                                                 for c in cases}},
    }


_HEADER_SLACK = 128  # bytes of a .npy header, for the size estimate


def trajectory_bytes(samples: int, torques: int, n: int, with_command: bool) -> int:
    """Bytes of a trajectory file with ``samples`` kept samples and ``torques`` torques."""
    columns = 1 + 3 * n
    return 8 * (samples * columns + torques * n * (2 if with_command else 1)) \
        + 6 * _HEADER_SLACK


class TrajectoryFile:
    """Sink writing one run's kept samples to ``path`` (see the module docstring)."""

    def __init__(self, path: Path, scenario, n: int, with_command: bool = False,
                 about: dict | None = None):
        self.path, self.scenario, self.n = Path(path), scenario, n
        self.about = {} if about is None else about
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._dir = Path(tempfile.mkdtemp(prefix=f".{self.path.stem}.", dir=self.path.parent))
        names = ["t", "q", "dq", "q_ref", "u"] + (["u_cmd"] if with_command else [])
        self._files = {name: open(self._dir / name, "wb") for name in names}
        self._rows = dict.fromkeys(names, 0)

    def _append(self, name: str, rows: np.ndarray) -> None:
        rows = np.ascontiguousarray(rows, dtype="<f8")
        self._files[name].write(rows.tobytes())
        self._rows[name] += rows.shape[0]

    def __call__(self, t, x, xi, u, u_cmd) -> None:
        n = self.n
        self._append("t", t)
        self._append("q", x[:, :n])
        self._append("dq", x[:, n:])
        if len(t):
            self._append("q_ref", self.scenario.reference_angles(t))
        self._append("u", u)
        if "u_cmd" in self._files:
            self._append("u_cmd", u_cmd)

    def close(self) -> Path:
        """Write the ``.npz`` into place (atomically) and remove the temporary folder."""
        for handle in self._files.values():
            handle.close()
        with atomic_path(self.path) as target, \
                zipfile.ZipFile(target, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as z:
            for name in self._files:
                shape = (self._rows[name],) if name == "t" else (self._rows[name], self.n)
                header = {"descr": "<f8", "fortran_order": False, "shape": shape}
                with z.open(f"{name}.npy", "w", force_zip64=True) as member, \
                        open(self._dir / name, "rb") as raw:
                    np.lib.format.write_array_header_2_0(member, header)
                    shutil.copyfileobj(raw, member, 1 << 20)
            for name, value in self.about.items():
                with z.open(f"{name}.npy", "w") as member:
                    np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)
        shutil.rmtree(self._dir, ignore_errors=True)
        return self.path

    def discard(self) -> None:
        """Remove everything written so far."""
        for handle in self._files.values():
            handle.close()
        shutil.rmtree(self._dir, ignore_errors=True)

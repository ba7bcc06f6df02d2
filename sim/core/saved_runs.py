"""Saved runs: one ``.npz`` per run, written while it is simulated and read back as data.

Layout of a results folder's ``trajectories/<case>_<ctl>[_<reading>].npz`` (the reading
``paper`` has no suffix)::

    t (M,)  q, dq, q_ref (M, n)  u (M', n)    s, rad, rad/s, N m; u[j] held on [t[j], t[j] + dt)
    u_cmd (M', n)                              with a hardware profile: the torques the law
                                               commanded before saturation and delay
    case, controller, variant, model           what ran (text)
    p, parameter_names                         the model's parameters
    points.*                                   the model's forward kinematics as a tape
    diverged_at ()                             a run that diverged: when (s); absent when
                                               it completed

Long runs stream to disk while they are simulated: a :class:`TrajectoryFile` is a sink of
:meth:`sim.engine.simulator.Simulator.simulate` that appends every chunk of kept samples to
one raw file per array in a temporary folder beside the target (memory for one chunk only);
:meth:`TrajectoryFile.close` assembles the ``.npz`` (uncompressed members, the layout
``numpy.savez`` writes) and moves it into place with one rename, and
:meth:`TrajectoryFile.discard` removes it without a trace.

A saved run is data: :func:`read_trajectory` reads it with size limits and no pickles, and
rebuilds the forward kinematics from its tape by arithmetic alone
(:mod:`armctl.base.tape`), so that opening a file someone sent never runs code.
"""
from __future__ import annotations

import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from armctl.base.npz import MAX_RATIO, NpzError, npz_headers, read_npz
from armctl.base.tape import TAPE_KEYS, TapeError, function_from_tape, tape_of
from sim.core.outputs import atomic_path
from sim.core.trajectory import NamedSignals

__all__ = ["trajectory_name", "trajectory_about", "read_trajectory", "trajectory_path",
           "StoredRun", "TrajectoryFile", "trajectory_bytes"]


def trajectory_name(case: str, controller: str, reading: str) -> str:
    """``trajectories/<case>_<ctl>[_<reading>].npz``, relative to the results folder."""
    suffix = "" if reading == "paper" else f"_{reading}"
    return f"trajectories/{case}_{controller}{suffix}.npz"


def trajectory_about(case: str, controller: str, reading: str, model) -> dict:
    """What a trajectory file says of its run: ``case``, ``controller``, ``variant``,
    ``model`` (its name), ``parameter_names`` and ``p`` (their values), and the model's
    generated forward kinematics ``points(q, p) -> (3, n+1)`` as its tape, the arrays
    ``points.ops``, ``points.consts``, ... of :mod:`armctl.base.tape` (numbers only, never
    code), so that the run can be drawn without the model's folder (:func:`read_trajectory`)."""
    tape = tape_of(model.functions["points"])
    text = {"case": case, "controller": controller, "variant": reading, "model": model.name}
    return {"p": model.p, "parameter_names": np.array(model.parameter_names),
            **{f"points.{k}": tape[k] for k in TAPE_KEYS},
            **{k: np.str_(v) for k, v in text.items()}}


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
class StoredRun(NamedSignals):
    """A trajectory file read back: the run's angles and how to draw its arm; its signals by
    name are ``t``, ``q<i>`` and ``q_ref<i>`` (rad).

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
    case, controller, reading, model : str
        What ran.
    diverged_at : float or None
        When the run diverged (s), None if it completed (or an older file does not say).
    """

    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    p: np.ndarray
    parameter_names: tuple
    points: ca.Function
    case: str
    controller: str
    reading: str
    model: str
    diverged_at: float | None = None

    def _groups(self) -> dict:
        return {"q": self.q, "q_ref": self.q_ref}


def read_trajectory(path: Path) -> StoredRun:
    """Read a file of :class:`TrajectoryFile`; ValueError names the file and what it lacks.

    The file is data: its arrays are read with :func:`armctl.base.npz.read_npz`'s limits and
    without pickles, and the drawing's forward kinematics is rebuilt from its tape by
    arithmetic only (:func:`armctl.base.tape.function_from_tape`); nothing in it can load
    or run code.
    """
    path = Path(path)
    needed = ["t", "q", "q_ref", "p", "parameter_names", "case", "controller", "variant",
              "model"]
    wanted = {*needed, "diverged_at", *(f"points.{k}" for k in TAPE_KEYS)}
    try:
        headers = npz_headers(path, wanted)  # shapes first: nothing is loaded yet
        missing = [k for k in needed if k not in headers]
        if any(f"points.{k}" not in headers for k in TAPE_KEYS):
            missing.append("points.* (the tape of its forward kinematics)")
        if missing:
            raise ValueError(f"{path}: not an armctl trajectory with its model, missing "
                             f"{missing} (an older armctl wrote it: run the study again)")
        t, q, q_ref = (headers[k][0] for k in ("t", "q", "q_ref"))
        if len(t) != 1 or len(q) != 2 or q[0] != t[0] or q_ref != q:
            raise ValueError(f"{path}: t {t}, q {q} and q_ref {q_ref} must be (N+1,), "
                             "(N+1, n), (N+1, n)")
        stored = read_npz(path, names=wanted, max_ratio=MAX_RATIO)  # dq, u are not needed
    except NpzError as err:
        raise ValueError(f"{path}: not a trajectory file ({err})") from None
    t, q, q_ref = stored["t"], stored["q"], stored["q_ref"]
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
    text = {k: str(stored[k]) for k in ("case", "controller", "model")}
    text["reading"] = str(stored["variant"])  # the file's key for the reading
    diverged_at = None
    if "diverged_at" in stored:
        at = stored["diverged_at"]
        if at.dtype.kind != "f" or at.size != 1 or not np.isfinite(at).all():
            raise ValueError(f"{path}: 'diverged_at' must be one finite number of seconds")
        diverged_at = float(at.ravel()[0])
    return StoredRun(t=t, q=q, q_ref=q_ref, p=p, points=points, diverged_at=diverged_at,
                     parameter_names=tuple(str(s) for s in stored["parameter_names"]), **text)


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

    def close(self, diverged_at: float | None = None) -> Path:
        """Write the ``.npz`` into place (atomically) and remove the temporary folder; a run
        that diverged says when (``diverged_at``, s), one that completed writes nothing more."""
        if diverged_at is not None:
            self.about = {**self.about, "diverged_at": np.float64(diverged_at)}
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

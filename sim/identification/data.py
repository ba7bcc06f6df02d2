"""Experiments in: recorded joint data from CSV, NPZ or an armctl trajectory file.

- **CSV** with a header: ``t``, then ``q_<joint>`` and ``tau_<joint>`` for every joint of
  the model (its manifest's joint names), optionally ``dq_<joint>`` and ``ddq_<joint>``
  (all joints or none); s, rad, rad/s, rad/s^2, N m (m, m/s, m/s^2, N for a prismatic
  joint). Columns in any order; no other column.
- **NPZ** with arrays ``t`` (N,), ``q`` and ``tau`` (N, n), optionally ``dq``, ``ddq``.
- **An armctl trajectory** (``trajectories/*.npz`` of a study run): ``t``, ``q``, ``dq`` and
  the applied torque ``u`` (under a hardware profile, after its torque limit and delay).
  ``u[j]`` is held over ``[t_j, t_j+1)``, so the effort at sample ``j`` is taken as
  ``(u[j-1] + u[j]) / 2``, what the rates' central difference there sees (the half-step
  lag otherwise costs about ``pi f dt`` of a component of frequency ``f``).

Every file is checked whole before any fit: times strictly increasing and uniformly
spaced (within 1 % of the median step, which the zero-phase filter needs), every value
finite, the joints those of the model, and enough samples. A problem is a
:class:`DataError` whose one line names the file and the reason.
"""
from __future__ import annotations

import csv
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armctl.base.npz import NpzError, read_npz

__all__ = ["DataError", "Experiment", "read_experiment", "UNIFORM"]

#: Largest deviation of a time step from the median step, relative.
UNIFORM = 0.01
_MAX_BYTES = 2 << 30


class DataError(ValueError):
    """Recorded data that cannot be used (one line: the file and the reason)."""


@dataclass(frozen=True)
class Experiment:
    """One recorded experiment: ``t`` (N,), ``q``, ``tau`` (N, n), ``dq``/``ddq`` or None.

    ``source`` is the file, ``sha256`` its bytes' hash, ``kind`` ``"csv"``, ``"npz"`` or
    ``"trajectory"``.
    """

    source: str
    sha256: str
    kind: str
    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    dq: np.ndarray | None = None
    ddq: np.ndarray | None = None

    @property
    def samples(self) -> int:
        return self.t.size

    @property
    def dt(self) -> float:
        return float(np.median(np.diff(self.t)))


def _csv(path: Path, joints: list) -> dict:
    with open(path, newline="", encoding="utf-8") as handle:
        header = next(csv.reader(handle), None)
    if not header:
        raise DataError(f"{path}: empty file; expected a header line t,q_<joint>...,tau_<joint>...")
    header = [h.strip() for h in header]
    duplicates = sorted({h for h in header if header.count(h) > 1})
    if duplicates:
        raise DataError(f"{path}: column {duplicates[0]!r} appears twice")
    known = {"t"} | {f"{kind}_{j}" for kind in ("q", "dq", "ddq", "tau") for j in joints}
    unknown = [h for h in header if h not in known]
    if unknown:
        raise DataError(f"{path}: unknown column {unknown[0]!r}; the columns are t, then "
                        f"q_, tau_ (and optionally dq_, ddq_) of the joints {joints}")
    try:
        values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as err:
        raise DataError(f"{path}: not a table of numbers ({str(err).splitlines()[0]})") from None
    if values.shape[1] != len(header):
        raise DataError(f"{path}: {values.shape[1]} values per row, {len(header)} columns")
    column = {h: values[:, i] for i, h in enumerate(header)}
    out = {}
    for kind in ("t", "q", "tau", "dq", "ddq"):
        names = ["t"] if kind == "t" else [f"{kind}_{j}" for j in joints]
        present = [name for name in names if name in column]
        if not present and kind in ("dq", "ddq"):
            continue
        missing = [name for name in names if name not in column]
        if missing:
            raise DataError(f"{path}: missing column {missing[0]!r}" + (
                "" if kind == "t" else f" (every joint of the model needs {kind}_<joint>: "
                f"{joints})"))
        out[kind] = column["t"] if kind == "t" else np.column_stack([column[m] for m in names])
    return out


def _npz(path: Path, n: int) -> tuple[str, dict]:
    try:
        arrays = read_npz(path, max_total=_MAX_BYTES)
    except (NpzError, OSError, ValueError) as err:
        raise DataError(f"{path}: not a readable .npz ({err})") from None
    if "u" in arrays and "tau" not in arrays and "controller" in arrays:
        kind = "trajectory"
        for key in ("t", "q", "dq"):
            if key not in arrays:
                raise DataError(f"{path}: an armctl trajectory without {key!r}")
        count = min(arrays["t"].shape[0], arrays["u"].shape[0])
        u = np.asarray(arrays["u"][:count], dtype=float)
        # u[j] is held over [t_j, t_j+1): the effort about sample j is the mean of the two
        # held values either side of it (a central difference of the rates sees both)
        out = {"t": arrays["t"][1:count], "q": arrays["q"][1:count],
               "dq": arrays["dq"][1:count], "tau": (u[:-1] + u[1:]) / 2}
    else:
        kind = "npz"
        allowed = {"t", "q", "tau", "dq", "ddq"}
        unknown = sorted(set(arrays) - allowed)
        if unknown:
            raise DataError(f"{path}: unknown array {unknown[0]!r}; expected t, q, tau and "
                            "optionally dq, ddq")
        for key in ("t", "q", "tau"):
            if key not in arrays:
                raise DataError(f"{path}: missing array {key!r} (expected t, q, tau)")
        out = dict(arrays)
    for key, value in out.items():
        if value.dtype.kind not in "fiu":
            raise DataError(f"{path}: array {key!r} is not numeric")
        want = (out["t"].shape[0],) if key == "t" else (out["t"].shape[0], n)
        if key != "t" and value.ndim == 2 and value.shape[1] != n:
            raise DataError(f"{path}: array {key!r} has {value.shape[1]} joints; the model has {n}")
        if value.shape != want:
            raise DataError(f"{path}: array {key!r} has shape {value.shape}, expected {want}")
    return kind, {k: np.asarray(v, dtype=float) for k, v in out.items()}


def _check(path: Path, arrays: dict, minimum: int) -> None:
    for key, value in arrays.items():
        bad = ~np.isfinite(value)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise DataError(f"{path}: {key} is not finite (NaN or inf) at sample {row} "
                            f"(t = {arrays['t'][row]!r})" if key != "t" else
                            f"{path}: t is not finite at sample {row}")
    t = arrays["t"]
    if t.size < minimum:
        raise DataError(f"{path}: {t.size} samples; at least {minimum} are needed for the "
                        "parameters and the filter")
    steps = np.diff(t)
    if (steps == 0).any():
        k = int(np.flatnonzero(steps == 0)[0])
        raise DataError(f"{path}: duplicate time t = {t[k]!r} at samples {k} and {k + 1}")
    if (steps < 0).any():
        k = int(np.flatnonzero(steps < 0)[0])
        raise DataError(f"{path}: times not increasing: t = {t[k]!r} then {t[k + 1]!r} at "
                        f"sample {k + 1}")
    median = np.median(steps)
    off = np.abs(steps - median) > UNIFORM * median
    if off.any():
        k = int(np.flatnonzero(off)[0])
        raise DataError(f"{path}: non-uniform sampling: step {steps[k]!r} s at sample {k + 1}, "
                        f"median {median!r} s (the zero-phase filter needs uniform samples; "
                        "resample the data)")


def read_experiment(path, joints: list, minimum: int = 2) -> Experiment:
    """Read and check one experiment for a model with ``joints`` (names, base to tip);
    ``minimum`` is the fewest samples accepted."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise DataError(f"{path}: cannot read ({err.strerror or err})") from None
    sha = hashlib.sha256(data).hexdigest()
    suffix = path.suffix.lower()
    if suffix == ".csv":
        kind, arrays = "csv", _csv(path, joints)
    elif suffix == ".npz":
        kind, arrays = _npz(path, len(joints))
    else:
        raise DataError(f"{path}: unknown format {path.suffix or '(no suffix)'!r}; give a .csv "
                        "or .npz file")
    _check(path, arrays, minimum)
    return Experiment(source=str(path), sha256=sha, kind=kind, t=arrays["t"], q=arrays["q"],
                      tau=arrays["tau"], dq=arrays.get("dq"), ddq=arrays.get("ddq"))

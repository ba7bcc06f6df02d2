"""The per-sample results of a Monte Carlo study, on disk as they complete.

A study of S samples runs every controller on every case for each sample. Its results
must not be held in memory (S has no bound), so each finished chunk of samples is written
at once into one file per (controller, case): row ``k`` holds sample ``k``'s record,
``2 + 6 n`` little-endian float64 (:data:`FIELDS`, n per joint)::

    [diverged (0 or 1), diverged_at (s; NaN if completed),
     mse (n, rad^2), eci (n, N^2 m^2 s), max_error (n, rad),
     tv_rate (n, N m/s), sign_change_rate (n, 1/s), reversal_rate (n, 1/s)]

Chunks may finish in any order (Dask); each is written at its rows' offset. The summaries
read one field at a time, the completed samples only (:meth:`SampleRecords.field`), and
``robustness.json`` is streamed from the rows (:meth:`SampleRecords.summaries`), so memory
holds one chunk while running and about ``8 (n + 2)`` bytes per sample while summarising.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

__all__ = ["SampleRecords", "FIELDS", "record_bytes"]

#: Per-joint fields of a completed sample's record, in row order.
FIELDS = ("mse", "eci", "max_error", "tv_rate", "sign_change_rate", "reversal_rate")
_BLOCK = 1 << 16  # rows read at a time


def record_bytes(n: int) -> int:
    """Bytes of one row for an ``n``-joint model."""
    return 8 * (2 + len(FIELDS) * n)


class SampleRecords:
    """The rows of ``samples`` samples for each (controller, case), in files under ``folder``."""

    def __init__(self, folder: Path, controllers, cases, n: int, samples: int):
        self.folder, self.n, self.samples = Path(folder), n, samples
        self.width = 2 + len(FIELDS) * n
        self.folder.mkdir(parents=True, exist_ok=True)
        self._fds = {}
        for ctl in controllers:
            for case in cases:
                fd = os.open(self.folder / f"{ctl}_{case}.f64", os.O_RDWR | os.O_CREAT, 0o600)
                os.ftruncate(fd, samples * 8 * self.width)  # sparse until written
                self._fds[(ctl, case)] = fd

    def close(self) -> None:
        for fd in self._fds.values():
            os.close(fd)
        self._fds = {}

    def __enter__(self) -> "SampleRecords":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- writing ------------------------------------------------------------------------

    def _row(self, summary: dict) -> np.ndarray:
        row = np.full(self.width, math.nan)
        if summary["diverged"]:
            row[0], row[1] = 1.0, summary["diverged_at"]
        else:
            row[0] = 0.0
            for j, name in enumerate(FIELDS):
                row[2 + j * self.n: 2 + (j + 1) * self.n] = summary[name]
        return row

    def store(self, indices, result: dict) -> None:
        """Write ``result`` (``{controller: {case: [summary per index]}}``) at ``indices``."""
        indices = list(indices)
        for (ctl, case), fd in self._fds.items():
            rows = np.array([self._row(s) for s in result[ctl][case]], dtype="<f8")
            contiguous = indices == list(range(indices[0], indices[0] + len(indices)))
            for start, part in ([(indices[0], rows)] if contiguous else
                                [(i, rows[k:k + 1]) for k, i in enumerate(indices)]):
                os.pwrite(fd, part.tobytes(), start * 8 * self.width)

    # --- reading ------------------------------------------------------------------------

    def _blocks(self, key):
        """``(start, rows)`` of the file of ``key``, ``_BLOCK`` rows at a time."""
        fd, size = self._fds[key], 8 * self.width
        for start in range(0, self.samples, _BLOCK):
            count = min(_BLOCK, self.samples - start)
            data = os.pread(fd, count * size, start * size)
            yield start, np.frombuffer(data, dtype="<f8").reshape(count, self.width)

    def completed(self, ctl: str, case: str) -> np.ndarray:
        """Whether each sample completed (did not diverge), shape (samples,)."""
        out = np.empty(self.samples, dtype=bool)
        for start, rows in self._blocks((ctl, case)):
            out[start: start + rows.shape[0]] = rows[:, 0] == 0.0
        return out

    def field(self, ctl: str, case: str):
        """``get(name)``: field ``name`` of :data:`FIELDS` for the completed samples, in
        sample order, shape (completed, n)."""
        mask = self.completed(ctl, case)
        count = int(mask.sum())

        def get(name: str) -> np.ndarray:
            j = 2 + FIELDS.index(name) * self.n
            out, filled = np.empty((count, self.n)), 0
            for start, rows in self._blocks((ctl, case)):
                keep = rows[mask[start: start + rows.shape[0]], j: j + self.n]
                out[filled: filled + keep.shape[0]] = keep
                filled += keep.shape[0]
            return out
        return get

    def summaries(self, ctl: str, case: str):
        """The record of every sample as robustness.json holds it, one after another."""
        n = self.n
        for _, rows in self._blocks((ctl, case)):
            for row in rows:
                if row[0]:
                    yield {"diverged": True, "diverged_at": float(row[1])}
                else:
                    yield {"diverged": False, **{name: row[2 + j * n: 2 + (j + 1) * n].tolist()
                                                 for j, name in enumerate(FIELDS)}}

"""A run's trajectory streamed to disk while it is simulated, as one ``.npz`` at the end.

A :class:`TrajectoryFile` is a sink of :meth:`sim.engine.simulator.Simulator.simulate`: every
chunk of kept samples is appended to one raw file per array in a temporary folder beside the
target, so a run of any length needs memory for one chunk only. :meth:`TrajectoryFile.close`
assembles the arrays into the ``.npz`` (uncompressed members, the layout ``numpy.savez``
writes, so ``numpy.load`` reads it as usual), moves it into place with one rename and
removes the temporary folder; :meth:`TrajectoryFile.discard` removes it without a trace.

Arrays: ``t`` (M,), ``q``, ``dq``, ``q_ref`` (M, n), ``u`` (M', n) with ``u[j]`` held on
``[t[j], t[j] + dt)``, and with ``with_command`` also ``u_cmd`` (M', n), the torques the law
commanded before saturation and delay; ``about`` adds small arrays that say what ran
(:func:`sim.study.results.trajectory_about`).
"""
from __future__ import annotations

import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from sim.outputs import atomic_path

__all__ = ["TrajectoryFile", "trajectory_bytes"]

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

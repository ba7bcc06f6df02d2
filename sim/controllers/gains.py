"""Numeric gains that can become runtime inputs of the compiled closed loop."""
from __future__ import annotations

import copy

import casadi as ca
import numpy as np

__all__ = ["GainsMixin"]


class GainsMixin:
    """Mixin for controllers whose numeric gains may become runtime inputs.

    A controller stores its gains in ``self.gains`` (name -> 2-D array) and reads
    them in its law through :meth:`gain`. Normally that returns the numbers, which
    the engine then bakes into the compiled code. :meth:`with_symbolic_gains`
    returns a copy whose :meth:`gain` returns slices of one symbol ``theta``
    instead, so that sweeps and tuning change gains without recompiling. The
    order of ``theta`` is that of :meth:`gain_vector`: gains in dictionary order,
    each flattened column-major.
    """

    gains: dict
    _symbolic_gains: dict | None = None

    def gain(self, name: str):
        """Gain ``name`` as a CasADi matrix (numeric, or symbolic in a symbolic copy)."""
        if self._symbolic_gains is not None:
            return self._symbolic_gains[name]
        return ca.DM(self.gains[name])

    def optional_gain(self, name: str):
        """:meth:`gain` if the controller has it, else None (e.g. no boundary layer)."""
        return self.gain(name) if name in self.gains else None

    def gain_vector(self) -> np.ndarray:
        """All gains flattened (column-major), in dictionary order."""
        parts = [np.asarray(v, dtype=float).ravel(order="F") for v in self.gains.values()]
        return np.concatenate(parts) if parts else np.zeros(0)

    def _slices(self):
        """``(name, start, rows, cols)`` of each gain inside :meth:`gain_vector`."""
        offset = 0
        for name, value in self.gains.items():
            rows, cols = np.shape(value)
            yield name, offset, rows, cols
            offset += rows * cols

    def with_symbolic_gains(self):
        """``(copy, theta)``: a copy reading its gains from the SX symbol ``theta``."""
        theta = ca.SX.sym("theta", self.gain_vector().size)
        twin = copy.copy(self)
        twin._symbolic_gains = {name: ca.reshape(theta[i: i + r * c], r, c)
                                for name, i, r, c in self._slices()}
        return twin, theta

    def with_gains(self, **updates) -> "GainsMixin":
        """A numeric copy with the named gains replaced (same shapes)."""
        for name, value in updates.items():
            if np.shape(value) != np.shape(self.gains[name]):
                raise ValueError(f"gain {name} must have shape {np.shape(self.gains[name])}, "
                                 f"got {np.shape(value)}")
        twin = copy.copy(self)
        twin.gains = {**self.gains, **{k: np.asarray(v, dtype=float) for k, v in updates.items()}}
        return twin

    def with_gain_vector(self, theta) -> "GainsMixin":
        """A numeric copy with its gains replaced by those in ``theta`` (same order)."""
        theta = np.asarray(theta, dtype=float).ravel()
        if theta.size != self.gain_vector().size:
            raise ValueError(f"gain vector must have {self.gain_vector().size} entries, got {theta.size}")
        twin = copy.copy(self)
        twin.gains = {name: theta[i: i + r * c].reshape((r, c), order="F")
                      for name, i, r, c in self._slices()}
        return twin

"""A model folder's regressor ``Y(q, dq, ddq)`` stacked over many samples.

``Y`` at the samples runs as one compiled C loop (:mod:`sim.identification.compiled`,
built once per model and cached), else in CasADi's virtual machine in chunks.

For ``N`` samples the stacked regressor ``W`` (``N n`` x ``P``) holds the rows of joint 1
at every sample, then joint 2, ... (joint-major), so that ``tau = W pi`` with ``tau`` the
measured efforts stacked the same way and per-joint weights are one scale per block.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim.identification.compiled import compiled_regressor

__all__ = ["Regressor", "RegressorError", "regressor_of"]

_CHUNK = 4096  # samples per call of the mapped regressor


class RegressorError(ValueError):
    """The model folder has no regressor (a folder from an older derive)."""


@dataclass(frozen=True)
class Regressor:
    """``tau = Y(q, dq, ddq, p) pi`` of a loaded model (:class:`sim.core.model.Model`).

    Attributes
    ----------
    names, units : list of str (P,)
        The standard parameters (``m_1, mcx_1, ..., Izz_n, b_1.., fc_1.., ia_1..``).
    nominal : ndarray (P,)
        ``pi`` of the model at its parameters ``p`` (the URDF's values by default).
    """

    model: object
    names: list
    units: list
    nominal: np.ndarray
    _mapped: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def n(self) -> int:
        return self.model.n

    @property
    def size(self) -> int:
        return len(self.names)

    def samples(self, q, dq, ddq) -> np.ndarray:
        """``Y`` at every sample, shape (N, n, P); ``q, dq, ddq`` are (N, n)."""
        q, dq, ddq = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, dq, ddq))
        if "compiled" not in self._mapped:
            self._mapped["compiled"] = compiled_regressor(self.model.functions["Y"],
                                                          self.model.name)
        if self._mapped["compiled"] is not None:
            return self._mapped["compiled"](q, dq, ddq, self.model.p)
        return self.interpreted(q, dq, ddq)

    def interpreted(self, q, dq, ddq) -> np.ndarray:
        """:meth:`samples` in CasADi's virtual machine (the same values to the last bit)."""
        q, dq, ddq = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, dq, ddq))
        count = q.shape[0]
        out = np.empty((count, self.n, self.size))
        for start in range(0, count, _CHUNK):
            stop = min(start + _CHUNK, count)
            size = stop - start
            mapped = self._mapped.get(size)
            if mapped is None:  # building a map costs more than evaluating a small one
                mapped = self._mapped[size] = self.model.functions["Y"].map(size, "serial")
            block = np.asarray(mapped(q[start:stop].T, dq[start:stop].T, ddq[start:stop].T,
                                      np.repeat(self.model.p[:, None], size, axis=1)))
            out[start:stop] = block.reshape(self.n, size, self.size).transpose(1, 0, 2)
        return out

    def stacked(self, q, dq, ddq, columns=None) -> np.ndarray:
        """The joint-major stacked regressor ``W`` (N n, P), or only ``columns`` of it."""
        Y = self.samples(q, dq, ddq)
        if columns is not None:
            Y = Y[:, :, columns]
        return Y.transpose(1, 0, 2).reshape(-1, Y.shape[2])

    def torques(self, pi, q, dq, ddq) -> np.ndarray:
        """Predicted efforts ``Y pi`` at every sample, shape (N, n)."""
        return self.samples(q, dq, ddq) @ np.asarray(pi, dtype=float)


def regressor_of(model) -> Regressor:
    """The regressor of ``model`` and its parameter table, or a :class:`RegressorError`."""
    table = model.manifest.get("regressor")
    if not table or "Y" not in model.functions or "pi" not in model.functions:
        raise RegressorError(f"model {model.name} has no regressor Y (its folder is from an "
                             "older armctl: derive it again, armctl derive --urdf FILE or "
                             "--links N)")
    names = [entry["name"] for entry in table["parameters"]]
    units = [entry["unit"] for entry in table["parameters"]]
    nominal = np.asarray(model.functions["pi"](model.p), dtype=float).ravel()
    return Regressor(model=model, names=names, units=units, nominal=nominal)

"""The virtual-machine backend: ``mapaccum`` chunks of the step in CasADi (no compiler)."""
from __future__ import annotations

import casadi as ca
import numpy as np

from sim.engine.graph import build_chunk
from sim.engine.layout import RECORDED, RunLayout, accumulator_layout

__all__ = ["VMBackend"]


class VMBackend:
    """``mapaccum`` chunks of the step in the CasADi virtual machine (no compiler needed)."""

    kind = "vm"
    CHUNK = 4096  # steps per virtual-machine call

    def __init__(self, step: ca.Function, layout: RunLayout):
        self.step, self.layout = step, layout
        self._chunks: dict[int, ca.Function] = {}
        self._bad = layout.sample.slice("acc").start + accumulator_layout(layout.n).slice("bad").start
        self._recorded = np.concatenate([np.arange(layout.sample.size)[layout.sample.slice(b)]
                                         for b in RECORDED])

    def _chunk(self, steps: int) -> ca.Function:
        if steps not in self._chunks:
            self._chunks[steps] = build_chunk(self.step, steps, self.layout.per_step)
        return self._chunks[steps]

    def run(self, z0: np.ndarray, constants: dict, w, steps: int, save_every: int,
            rec_z=None, rec_u=None, rec_u_cmd=None) -> tuple[np.ndarray, int]:
        z, taken, saved_z, saved_u = z0, 0, 0, 0
        while taken < steps:
            size = min(self.CHUNK, steps - taken)
            args = {name: constants[name] for name in self.layout.constants}
            for name in self.layout.per_step:
                args[name] = w[taken: taken + size].T
            out = self._chunk(size).call({"z": z, **args})
            Z, U, Uc = (np.asarray(out[key]) for key in ("z_all", "u", "u_cmd"))
            bad = np.flatnonzero(Z[self._bad] != 0)
            if bad.size:
                size = int(bad[0]) + 1
                Z, U, Uc = Z[:, :size], U[:, :size], Uc[:, :size]
            g = int(z[0]) + np.arange(size)  # global index of each step's start
            at_u = g % save_every == 0
            at_z = (g + 1) % save_every == 0
            if rec_u is not None:
                rec_u[saved_u: saved_u + at_u.sum()] = U[:, at_u].T
            if rec_u_cmd is not None:
                rec_u_cmd[saved_u: saved_u + at_u.sum()] = Uc[:, at_u].T
            if rec_z is not None:
                rec_z[saved_z: saved_z + at_z.sum()] = Z[self._recorded][:, at_z].T
            saved_u, saved_z = saved_u + int(at_u.sum()), saved_z + int(at_z.sum())
            z, taken = Z[:, -1].copy(), taken + size
            if bad.size:
                break
        return z, taken

"""A compiled loop ``z <- f(z, constants)`` over many steps, for sums along a horizon.

``f`` is any SX function whose first input ``z`` is the carried state and whose only output
is the next one (e.g. ``[k + 1, acc + g(k dt)]``); :class:`Reduction` compiles the loop
once (cached like the closed loop) and runs it with ``z`` carried in place, so a sum over
millions of samples costs a few nanoseconds each. Without a compiler the same loop runs as
``mapaccum`` chunks in the CasADi virtual machine.
"""
from __future__ import annotations

import ctypes
import hashlib
from pathlib import Path

import casadi as ca
import numpy as np

from sim.engine.backends.cache import find_compiler, load_or_build
from sim.engine.backends.codegen import function_source

__all__ = ["Reduction"]

_POINTER = ctypes.c_void_p
_VM_CHUNK = 4096

_TEMPLATE = r"""
#include <math.h>
{step}
void {name}_reduce(double* z, const double* const* constants, long long steps) {{
  double zb[{nz}];
  const double* arg[{n_in}];
  double* res[1];
  long long k, i;
{wiring}
  res[0] = zb;
  arg[0] = z;
  for (k = 0; k < steps; ++k) {{
    {name}_step(arg, res);
    for (i = 0; i < {nz}; ++i) z[i] = zb[i];
  }}
}}
"""


class Reduction:
    """The loop ``z_{k+1} = f(z_k, c_1, c_2, ...)`` of one SX function ``f``."""

    def __init__(self, fun: ca.Function, name: str, cache: Path | None = None):
        self.fun, self.name = fun, name
        self.constants = fun.name_in()[1:]
        self._reduce = None
        if find_compiler() is not None:
            wiring = "\n".join(f"  arg[{i + 1}] = constants[{i}];"
                               for i in range(len(self.constants)))

            def write_source(path):
                Path(path).write_text(_TEMPLATE.format(
                    step=function_source(fun, f"{name}_step"), name=name,
                    nz=fun.size1_in(0), n_in=fun.n_in(), wiring=wiring))

            key = [fun.serialize(), hashlib.sha256(_TEMPLATE.encode()).hexdigest()]
            library, _ = load_or_build(name, key, write_source, cache, symbol=f"{name}_reduce")
            self._reduce = getattr(library, f"{name}_reduce")
            self._reduce.restype = None
            self._reduce.argtypes = [_POINTER, _POINTER, ctypes.c_longlong]
            self._library = library

    def run(self, z0, constants: dict, steps: int) -> np.ndarray:
        """``z`` after ``steps`` steps from ``z0``, with the named constant inputs."""
        z = np.array(z0, dtype=float).ravel()
        values = [np.ascontiguousarray(constants[name], dtype=float) for name in self.constants]
        if self._reduce is not None:
            table = (_POINTER * len(values))(*[v.ctypes.data_as(_POINTER) for v in values])
            self._reduce(z.ctypes.data_as(_POINTER), ctypes.cast(table, _POINTER), steps)
            return z
        done = 0
        while done < steps:
            size = min(_VM_CHUNK, steps - done)
            z = np.asarray(self.fun.mapaccum("chunk", size)(z, *values))[:, -1].copy()
            done += size
        return z

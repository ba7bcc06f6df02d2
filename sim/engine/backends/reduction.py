"""A compiled loop ``z <- f(z, constants)`` over many steps, for sums along a horizon.

``f`` is any SX function whose first input ``z`` is the carried state and whose only output
is the next one (e.g. ``[k + 1, acc + g(k dt)]``); :class:`Reduction` compiles the loop
once (cached like the closed loop) and runs it with ``z`` carried in place. Without a
compiler the same loop runs as ``mapaccum`` chunks in the CasADi virtual machine.

:class:`LaneReduction` runs W copies of such a loop side by side in the SIMD lanes of the
CPU (:mod:`sim.engine.backends.lanes`, vector math from libmvec where glibc has it): for a
sum over samples whose terms are independent, lane ``l`` takes samples ``l, l + W, ...``
and the caller adds the lanes, so a sum over millions of samples costs a few nanoseconds
each (the lanes' partial sums round differently from one sequential sum, to the last bits).
"""
from __future__ import annotations

import ctypes
import hashlib
from pathlib import Path

import casadi as ca
import numpy as np

from sim.engine.backends.cache import find_compiler, load_or_build
from sim.engine.backends.codegen import LIBMVEC, function_source, vector_preamble

__all__ = ["Reduction", "LaneReduction"]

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


_LANE_TEMPLATE = r"""
#include <math.h>
{preamble}
{step}
void {name}_reduce_lanes(double* z, const double* const* constants, long long steps) {{
  double zb[{nz} * V_W];
  const double* arg[{n_in}];
  double* res[1];
  long long k, i;
{wiring}
  res[0] = zb;
  arg[0] = z;
  for (k = 0; k < steps; ++k) {{
    {name}_step(arg, res);
    for (i = 0; i < {nz} * V_W; ++i) z[i] = zb[i];
  }}
}}
"""


class LaneReduction:
    """W copies of the loop ``z_{k+1} = f(z_k, c_1, ...)`` in SIMD lanes, one per lane.

    ``z`` and every constant are given per lane, shape ``(W, rows)``. Built only with a C
    compiler: :attr:`available` is False without one (use :class:`Reduction` then).
    """

    def __init__(self, fun: ca.Function, name: str, cache: Path | None = None,
                 width: int | None = None):
        from sim.engine.backends.lanes import LANE_FLAGS, native_width

        self.fun, self.name = fun, name
        self.width = native_width() if width is None else int(width)
        self.constants = fun.name_in()[1:]
        self.available = find_compiler() is not None
        if not self.available:
            return
        math = "fast" if self.width in LIBMVEC else "exact"
        wiring = "\n".join(f"  arg[{i + 1}] = constants[{i}];" for i in range(len(self.constants)))

        def write_source(path):
            Path(path).write_text(_LANE_TEMPLATE.format(
                preamble=vector_preamble(self.width, math),
                step=function_source(fun, f"{name}_step", self.width), name=name,
                nz=fun.size1_in(0), n_in=fun.n_in(), wiring=wiring))

        key = [fun.serialize(), hashlib.sha256(_LANE_TEMPLATE.encode()).hexdigest(), "lanes",
               self.width, math]
        library, _ = load_or_build(f"{name}_lanes{self.width}", key, write_source, cache,
                                   symbol=f"{name}_reduce_lanes", flags=LANE_FLAGS,
                                   libs=("-lmvec", "-lm") if math == "fast" else ("-lm",))
        self._reduce = getattr(library, f"{name}_reduce_lanes")
        self._reduce.restype = None
        self._reduce.argtypes = [_POINTER, _POINTER, ctypes.c_longlong]
        self._library = library

    def _interleaved(self, rows) -> np.ndarray:
        rows = np.asarray(rows, dtype=float).reshape(self.width, -1)
        return np.ascontiguousarray(rows.T.ravel())

    def run(self, z_lanes, constants: dict, steps: int) -> np.ndarray:
        """``z`` of every lane, shape ``(W, nz)``, after ``steps`` steps from ``z_lanes``."""
        if not self.available:
            raise RuntimeError("no C compiler: lane reductions need one")
        z = self._interleaved(z_lanes)
        values = [self._interleaved(constants[name]) for name in self.constants]
        table = (_POINTER * len(values))(*[v.ctypes.data_as(_POINTER) for v in values])
        self._reduce(z.ctypes.data_as(_POINTER), ctypes.cast(table, _POINTER), steps)
        return z.reshape(-1, self.width).T.copy()

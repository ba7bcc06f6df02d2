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
{preamble}
{step}
void {symbol}(double* z, const double* const* constants, long long steps) {{
  double zb[{rows}];
  const double* arg[{n_in}];
  double* res[1];
  long long k, i;
{wiring}
  res[0] = zb;
  arg[0] = z;
  for (k = 0; k < steps; ++k) {{
    {name}_step(arg, res);
    for (i = 0; i < {rows}; ++i) z[i] = zb[i];
  }}
}}
"""


def _compiled_loop(fun: ca.Function, name: str, cache: Path | None, width: int = 1):
    """The compiled ``symbol(z, constants, steps)`` of :data:`_TEMPLATE` for ``fun`` on
    ``width`` lanes (1: scalar C), and the library that holds it."""
    wiring = "\n".join(f"  arg[{i + 1}] = constants[{i}];" for i in range(fun.n_in() - 1))
    options = {}
    if width == 1:
        library_name, symbol, preamble, rows = name, f"{name}_reduce", "", f"{fun.size1_in(0)}"
        key = [fun.serialize(), hashlib.sha256(_TEMPLATE.encode()).hexdigest()]
    else:
        from sim.engine.backends.lanes import LANE_FLAGS

        math = "fast" if width in LIBMVEC else "exact"
        library_name, symbol = f"{name}_lanes{width}", f"{name}_reduce_lanes"
        preamble, rows = vector_preamble(width, math), f"{fun.size1_in(0)} * V_W"
        key = [fun.serialize(), hashlib.sha256(_TEMPLATE.encode()).hexdigest(), "lanes",
               width, math]
        options = {"flags": LANE_FLAGS,
                   "libs": ("-lmvec", "-lm") if math == "fast" else ("-lm",)}

    def write_source(path):
        Path(path).write_text(_TEMPLATE.format(
            preamble=preamble, step=function_source(fun, f"{name}_step", width), symbol=symbol,
            name=name, rows=rows, n_in=fun.n_in(), wiring=wiring))

    library, _ = load_or_build(library_name, key, write_source, cache, symbol=symbol, **options)
    loop = getattr(library, symbol)
    loop.restype = None
    loop.argtypes = [_POINTER, _POINTER, ctypes.c_longlong]
    return loop, library


def _call(loop, z: np.ndarray, values, steps: int) -> None:
    """``loop`` on ``z`` in place, the constants ``values`` (contiguous float64) by pointer."""
    table = (_POINTER * len(values))(*[v.ctypes.data_as(_POINTER) for v in values])
    loop(z.ctypes.data_as(_POINTER), ctypes.cast(table, _POINTER), steps)


class Reduction:
    """The loop ``z_{k+1} = f(z_k, c_1, c_2, ...)`` of one SX function ``f``."""

    def __init__(self, fun: ca.Function, name: str, cache: Path | None = None):
        self.fun, self.name = fun, name
        self.constants = fun.name_in()[1:]
        self._reduce = None
        if find_compiler() is not None:
            self._reduce, self._library = _compiled_loop(fun, name, cache)

    def run(self, z0, constants: dict, steps: int) -> np.ndarray:
        """``z`` after ``steps`` steps from ``z0``, with the named constant inputs."""
        z = np.array(z0, dtype=float).ravel()
        values = [np.ascontiguousarray(constants[name], dtype=float) for name in self.constants]
        if self._reduce is not None:
            _call(self._reduce, z, values, steps)
            return z
        done = 0
        while done < steps:
            size = min(_VM_CHUNK, steps - done)
            z = np.asarray(self.fun.mapaccum("chunk", size)(z, *values))[:, -1].copy()
            done += size
        return z


class LaneReduction:
    """W copies of the loop ``z_{k+1} = f(z_k, c_1, ...)`` in SIMD lanes, one per lane.

    ``z`` and every constant are given per lane, shape ``(W, rows)``. Built only with a C
    compiler: :attr:`available` is False without one (use :class:`Reduction` then).
    """

    def __init__(self, fun: ca.Function, name: str, cache: Path | None = None,
                 width: int | None = None):
        from sim.engine.backends.lanes import native_width

        self.fun, self.name = fun, name
        self.width = native_width() if width is None else int(width)
        self.constants = fun.name_in()[1:]
        self.available = find_compiler() is not None
        if self.available:
            self._reduce, self._library = _compiled_loop(fun, name, cache, self.width)

    def _interleaved(self, rows) -> np.ndarray:
        rows = np.asarray(rows, dtype=float).reshape(self.width, -1)
        return np.ascontiguousarray(rows.T.ravel())

    def run(self, z_lanes, constants: dict, steps: int) -> np.ndarray:
        """``z`` of every lane, shape ``(W, nz)``, after ``steps`` steps from ``z_lanes``."""
        if not self.available:
            raise RuntimeError("no C compiler: lane reductions need one")
        z = self._interleaved(z_lanes)
        values = [self._interleaved(constants[name]) for name in self.constants]
        _call(self._reduce, z, values, steps)
        return z.reshape(-1, self.width).T.copy()

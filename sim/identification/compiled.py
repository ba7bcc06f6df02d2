"""The regressor ``Y(q, dq, ddq, p)`` at many samples in compiled C, one call for them all.

For samples ``k = 0 .. N-1`` the loop writes ``Y(q_k, dq_k, ddq_k, p)`` (n x P) row-major
into ``out[k]``, so ``out`` is the (N, n, P) array :meth:`Regressor.samples
<sim.identification.regressor.Regressor.samples>` returns. The C of ``Y``'s instructions is
the engine's (:func:`sim.engine.backends.codegen.function_source`: CasADi's semantics
operation by operation, ``-ffp-contract=off``, so every entry equals the CasADi virtual
machine's to the last bit), compiled once per model and cached on disk like the closed loop
(:func:`sim.engine.backends.cache.load_or_build`, keyed by ``Y``'s serialisation). Without
a compiler, or when building fails, :func:`compiled_regressor` returns None after one
warning and the caller evaluates ``Y`` in CasADi's virtual machine.
"""
from __future__ import annotations

import ctypes
import hashlib
import warnings
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["CompiledRegressor", "compiled_regressor"]

_POINTER = ctypes.c_void_p

_TEMPLATE = r"""
#include <math.h>
{step}
void {symbol}(const double* q, const double* dq, const double* ddq, const double* p,
              double* out, long long count) {{
  const double* arg[4];
  double* res[1];
  long long k;
  arg[3] = p;
  for (k = 0; k < count; ++k) {{
    arg[0] = q + k * {n};
    arg[1] = dq + k * {n};
    arg[2] = ddq + k * {n};
    res[0] = out + k * {size};
    Y_row_major(arg, res);
  }}
}}
"""
_SYMBOL = "Y_samples"


def _row_major(Y: ca.Function) -> ca.Function:
    """``Y`` with its output transposed: CasADi stores (n, P) column-major, so the (P, n)
    transpose is (n, P) row-major, as NumPy's (N, n, P) array wants it."""
    inputs = Y.sx_in()
    return ca.Function("Y_row_major", inputs, [Y.call(inputs)[0].T])


class CompiledRegressor:
    """``Y`` at N samples per call of one compiled loop (module docstring)."""

    def __init__(self, loop, library, n: int, size: int, parameters: int):
        self._loop, self._library = loop, library  # the library stays loaded with it
        self.n, self.size, self.parameters = n, size, parameters

    def __call__(self, q, dq, ddq, p) -> np.ndarray:
        """``Y`` at every sample, shape (N, n, P); ``q, dq, ddq`` (N, n), ``p`` (len p,)."""
        q, dq, ddq = (np.ascontiguousarray(a, dtype=float) for a in (q, dq, ddq))
        p = np.ascontiguousarray(p, dtype=float).ravel()
        if p.size != self.parameters or any(a.ndim != 2 or a.shape[1] != self.n
                                            for a in (q, dq, ddq)):
            raise ValueError(f"compiled Y: q, dq, ddq must be (N, {self.n}) and p "
                             f"({self.parameters},)")
        count = q.shape[0]
        if dq.shape[0] != count or ddq.shape[0] != count:
            raise ValueError("compiled Y: q, dq and ddq must have as many samples")
        out = np.empty((count, self.n, self.size))
        self._loop(*(a.ctypes.data_as(_POINTER) for a in (q, dq, ddq, p, out)), count)
        return out


def compiled_regressor(Y: ca.Function, model_name: str, cache: Path | None = None
                       ) -> CompiledRegressor | None:
    """The compiled loop of ``Y`` (an SX function ``Y(q, dq, ddq, p)``), or None (after a
    warning) without a C compiler or when it cannot be built or loaded."""
    from sim.engine.backends.cache import find_compiler, load_or_build
    from sim.engine.backends.codegen import function_source

    if find_compiler() is None:
        warnings.warn(f"no C compiler found; evaluating the regressor of {model_name} in the "
                      "CasADi virtual machine (slower; set CC or install gcc)", RuntimeWarning,
                      stacklevel=3)
        return None
    n, size = Y.size1_out(0), Y.size2_out(0)
    try:
        row_major = _row_major(Y)
        key = [row_major.serialize(), hashlib.sha256(_TEMPLATE.encode()).hexdigest()]

        def write_source(path):
            Path(path).write_text(_TEMPLATE.format(
                step=function_source(row_major, "Y_row_major"), symbol=_SYMBOL, n=n,
                size=n * size))

        library, _ = load_or_build("regressor", key, write_source, cache, symbol=_SYMBOL)
    except (RuntimeError, NotImplementedError, TypeError, ValueError) as err:
        warnings.warn(f"{str(err).splitlines()[0]}; evaluating the regressor of {model_name} "
                      "in the CasADi virtual machine", RuntimeWarning, stacklevel=3)
        return None
    loop = getattr(library, _SYMBOL)
    loop.restype = None
    loop.argtypes = [_POINTER] * 5 + [ctypes.c_longlong]
    return CompiledRegressor(loop, library, n, size, Y.size1_in(3))

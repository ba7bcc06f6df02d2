"""Hand-written C baseline: compile ``bench/c/closed_loop.c`` at run time, call it via ctypes.

The library is built with ``gcc -O3 -shared -fPIC`` (the engine's flags) into
a temporary folder that :meth:`CLoop.close` removes; only the C source is
part of the repository. The C code writes the trajectory straight into NumPy
buffers allocated here.
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from bench.baselines.laws import Law

__all__ = ["C_SOURCE", "C_FLAGS", "CLoop"]

C_SOURCE = Path(__file__).resolve().parent.parent / "c" / "closed_loop.c"
C_FLAGS = ("-O3", "-shared", "-fPIC")

_dptr = ctypes.POINTER(ctypes.c_double)


def _ptr(a: np.ndarray | None):
    return None if a is None else a.ctypes.data_as(_dptr)


def _vec(a, size: int) -> np.ndarray:
    out = np.ascontiguousarray(a, dtype=float).ravel()
    if out.size != size:
        raise ValueError(f"expected {size} numbers, got {out.size}")
    return out


class CLoop:
    """The compiled C closed loop.

    Parameters
    ----------
    compiler : str
        C compiler command (default ``gcc``).

    Attributes
    ----------
    compile_seconds : float
        Wall time of the compilation.
    """

    def __init__(self, compiler: str = "gcc"):
        import time

        path = shutil.which(compiler)
        if path is None:
            raise RuntimeError(f"C compiler {compiler!r} not found")
        self._tmp = tempfile.mkdtemp(prefix="bench-c-")
        lib = Path(self._tmp) / "closed_loop.so"
        start = time.perf_counter()
        subprocess.run([path, *C_FLAGS, str(C_SOURCE), "-o", str(lib), "-lm"], check=True,
                       capture_output=True, text=True)
        self.compile_seconds = time.perf_counter() - start
        self.command = " ".join([compiler, *C_FLAGS, C_SOURCE.name, "-lm"])
        self._lib = ctypes.CDLL(str(lib))
        d, L = _dptr, ctypes.c_long
        sig = {"bench_run_ismc": [d, d, d, d, d, L, ctypes.c_double, d, d, d],
               "bench_run_lqrt": [d, d, d, d, L, ctypes.c_double, d, d, d],
               "bench_run_oismc": [d, d, d, d, d, d, d, d, L, ctypes.c_double, d, d, d]}
        for name, args in sig.items():
            fn = getattr(self._lib, name)
            fn.argtypes, fn.restype = args, ctypes.c_int

    def close(self) -> None:
        """Unload nothing (ctypes cannot), but remove the temporary folder."""
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def simulate(self, law: Law, x0, r, p, dt: float, steps: int, *, with_xi: bool = False):
        """Run ``steps`` steps; returns ``(x (N+1, 4), u (N, 2), xi (N+1, n_xi) or None)``."""
        x0, r, p = _vec(x0, 4), _vec(r, 8), _vec(p, 6)
        x = np.empty((steps + 1, 4))
        u = np.empty((steps, 2))
        xi = np.empty((steps + 1, law.n_states)) if with_xi else None
        out = (_ptr(x), _ptr(u), _ptr(xi))
        if law.name == "ismc":
            gains = np.concatenate([law.alpha1, law.alpha2, law.delta])
            pn = _vec(law.pn, 6)
            rc = self._lib.bench_run_ismc(_ptr(x0), _ptr(r), _ptr(p), _ptr(pn), _ptr(gains),
                                          steps, dt, *out)
        elif law.name == "lqrt":
            K = np.ascontiguousarray(law.K, dtype=float)
            rc = self._lib.bench_run_lqrt(_ptr(x0), _ptr(r), _ptr(p), _ptr(K), steps, dt, *out)
        elif law.name == "oismc":
            K, F, A, B = (np.ascontiguousarray(m, dtype=float)
                          for m in (law.K, law.F, law.A, law.B))
            delta = _vec(law.delta, 2)
            rc = self._lib.bench_run_oismc(_ptr(x0), _ptr(r), _ptr(p), _ptr(K), _ptr(F),
                                           _ptr(A), _ptr(B), _ptr(delta), steps, dt, *out)
        else:
            raise ValueError(f"no C loop for {law.name!r}")
        if rc != 0:
            raise ValueError(f"C loop rejected its arguments (code {rc}); mp must be 0")
        return x, u, xi

"""Hand-written C baseline: compile ``bench/c/closed_loop.c`` at run time, call it via ctypes.

One :class:`CLoop` is one build of the C: its compiler flags (the flag study tries several)
and its features (``disturbance``, ``noise``, ``metrics``: what the loop computes besides the
plant, the law and RK4). The library is built into a temporary folder that
:meth:`CLoop.close` removes; only the C source is part of the repository. The C writes the
final carried state in the engine's layout, so :func:`sim.engine.online_metrics.finalize`
turns it into the same :class:`~sim.core.metrics.RunMetrics` as an engine run.

The C is the loop *as derived*: the model's expressions in the order CasADi generated them,
so it equals the engine bit for bit when the engine runs them as derived
(``Simulator(..., regroup=False)``; on the planar arms the engine's default regroups them,
:func:`sim.engine.graph.default_regroup`). :meth:`CLoop.run_like` refuses a regrouped
simulator, and :func:`loops_as_derived` makes the studies' own simulators run as derived
for a comparison that goes through a study (the robustness lanes).
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bench.baselines.laws import Law

__all__ = ["C_SOURCE", "FLAG_SETS", "MEASURE_GROUPS", "Features", "STUDY", "ROBUSTNESS", "CLoop",
           "CRun", "law_index", "gain_vector", "loops_as_derived"]

C_SOURCE = Path(__file__).resolve().parent.parent / "c" / "closed_loop.c"
#: The flag study: every scalar build is tried with each, and the fastest kept. No fused
#: multiply-add anywhere (``-ffp-contract=off``, as the engine), so the bits stay the engine's.
FLAG_SETS = {"-O2": ("-O2",), "-O3": ("-O3",), "-O3 -march=native": ("-O3", "-march=native"),
             "-O2 -march=native": ("-O2", "-march=native")}
_COMMON = ("-ffp-contract=off", "-shared", "-fPIC")
_LAWS = ("ismc", "lqrt", "oismc")
_dptr = ctypes.POINTER(ctypes.c_double)


#: The measures of the C loop, by bit of ``-DWITH_MEASURES`` (see closed_loop.c).
MEASURE_GROUPS = ("mse_eci", "step", "chattering", "max_error", "divergence")


@dataclass(frozen=True)
class Features:
    """What the loop computes besides plant, law and RK4: the torque disturbance, the noise
    rows and which of :data:`MEASURE_GROUPS` (``-DWITH_...`` macros of closed_loop.c)."""

    disturbance: bool = True
    noise: bool = True
    measures: tuple = MEASURE_GROUPS

    def __post_init__(self):
        unknown = set(self.measures) - set(MEASURE_GROUPS)
        if unknown:
            raise ValueError(f"unknown measures {sorted(unknown)}; choose from {MEASURE_GROUPS}")

    @property
    def all_measures(self) -> bool:
        return set(self.measures) == set(MEASURE_GROUPS)

    @property
    def defines(self) -> tuple[str, ...]:
        mask = sum(1 << MEASURE_GROUPS.index(g) for g in set(self.measures))
        return (f"-DWITH_DISTURBANCE={int(self.disturbance)}", f"-DWITH_NOISE={int(self.noise)}",
                f"-DWITH_MEASURES={mask}")


#: The paper's study: no disturbance, no noise, the measures.
STUDY = Features(disturbance=False, noise=False)
#: The robustness workload: torque disturbances, noise and the measures.
ROBUSTNESS = Features()


def law_index(law: Law) -> int:
    return _LAWS.index(law.name)


def gain_vector(law: Law) -> np.ndarray:
    """The ``gains`` argument of ``bench_run`` for ``law`` (see closed_loop.c)."""
    if law.name == "ismc":
        parts = [law.alpha1, law.alpha2, law.delta]
    elif law.name == "lqrt":
        parts = [law.K]
    else:
        parts = [law.K, law.F, law.A, law.B, law.delta]
    return np.ascontiguousarray(np.concatenate([np.asarray(a, dtype=float).ravel() for a in parts]))


def _ptr(a: np.ndarray | None):
    return None if a is None else a.ctypes.data_as(_dptr)


def _vec(a, size: int, name: str) -> np.ndarray:
    out = np.ascontiguousarray(a, dtype=float).ravel()
    if out.size != size:
        raise ValueError(f"{name}: expected {size} numbers, got {out.size}")
    return out


@dataclass
class CRun:
    """One run of the C loop: the final carried state (engine layout), the steps taken and,
    if recorded, ``x`` (steps + 1, 4) and ``u`` (steps, 2)."""

    z_end: np.ndarray
    steps: int
    x: np.ndarray | None = None
    u: np.ndarray | None = None
    metrics: object = None


class CLoop:
    """One compiled build of the C closed loop.

    Parameters
    ----------
    flags : tuple of str
        Optimisation flags (one of :data:`FLAG_SETS`' values; ``-ffp-contract=off -shared
        -fPIC`` are always added).
    features : Features
    compiler : str
    """

    def __init__(self, flags=("-O3",), features: Features = ROBUSTNESS, compiler: str = "gcc"):
        path = shutil.which(compiler)
        if path is None:
            raise RuntimeError(f"C compiler {compiler!r} not found")
        self.flags, self.features = tuple(flags), features
        self._tmp = tempfile.mkdtemp(prefix="bench-c-")
        lib = Path(self._tmp) / "closed_loop.so"
        cmd = [path, *self.flags, *_COMMON, *features.defines, str(C_SOURCE), "-o", str(lib), "-lm"]
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        self.compile_seconds = time.perf_counter() - start
        self.command = " ".join([compiler, *self.flags, *_COMMON, *features.defines,
                                 "bench/c/closed_loop.c", "-lm"])
        self._lib = ctypes.CDLL(str(lib))
        d, L = _dptr, ctypes.c_long
        self._lib.bench_run.argtypes = [ctypes.c_int, d, d, d, d, d, d, d, d, L, ctypes.c_double,
                                        d, d, d]
        self._lib.bench_run.restype = L

    def close(self) -> None:
        """Remove the temporary folder (ctypes cannot unload the library)."""
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @staticmethod
    def nz(law: Law) -> int:
        """Size of the carried state: ``[k, x (4), xi, u_last (2), acc (33)]``."""
        return 1 + 4 + law.n_states + 2 + 33

    def run(self, law: Law, x0, r, p, m, steps: int, dt: float, *, d=None, w=None,
            record: bool = False, gains: np.ndarray | None = None) -> CRun:
        """``steps`` steps of ``law`` from ``x0`` on the plant ``p`` (see closed_loop.c).

        ``m`` is the engine's metric settings vector (tail start, max-error start, bound);
        ``w`` (steps, 6) the exogenous rows (noise on q, dq, torque); ``gains`` a packed
        :func:`gain_vector`, to skip repacking in timing loops.
        """
        x0, r, p, m = _vec(x0, 4, "x0"), _vec(r, 8, "r"), _vec(p, 6, "p"), _vec(m, 3, "m")
        pn = _vec(law.pn, 6, "pn")
        d = None if d is None else _vec(d, 8, "d")
        if w is not None:
            w = np.ascontiguousarray(w, dtype=float)
            if w.shape != (steps, 6):
                raise ValueError(f"w must have shape ({steps}, 6), got {w.shape}")
        g = gain_vector(law) if gains is None else gains
        z_end = np.empty(self.nz(law))
        x = np.empty((steps + 1, 4)) if record else None
        u = np.empty((steps, 2)) if record else None
        taken = self._lib.bench_run(law_index(law), _ptr(x0), _ptr(p), _ptr(pn), _ptr(r), _ptr(d),
                                    _ptr(m), _ptr(g), _ptr(w), steps, dt, _ptr(z_end), _ptr(x),
                                    _ptr(u))
        if taken < 0:
            raise ValueError("the C loop rejected its arguments")
        if record:
            x, u = x[: taken + 1], u[:taken]
        return CRun(z_end, int(taken), x, u)

    def run_like(self, law: Law, simulator, inputs: dict, *, w=None, record: bool = False,
                 gains: np.ndarray | None = None) -> CRun:
        """The run ``simulator.run(inputs, w)`` would make (inputs from
        :meth:`~sim.engine.simulator.Simulator.prepare`), in C, with its measures from the
        engine's own :meth:`~sim.engine.simulator.Simulator.metrics_of` (none for a build
        without all the measures)."""
        from sim.engine.layout import hardware_layout

        if simulator.options.regroup:
            raise ValueError("the C loop is the loop as derived: build the simulator with "
                             "regroup=False")
        hw = hardware_layout(simulator.model.n).split(inputs["hw"])
        if simulator.options.sampled or np.isfinite(hw["torque_limit"]).any() \
                or hw["viscous"].any() or hw["coulomb"].any():
            raise NotImplementedError("the C loop has the ideal hardware only")
        st = simulator.settings
        out = self.run(law, inputs["x0"], inputs["r"], inputs["p"], inputs["m"], st.steps, st.dt,
                       d=inputs["d"], w=w, record=record, gains=gains)
        if self.features.all_measures:
            out.metrics = simulator.metrics_of(out.z_end, inputs, out.steps)
        return out


@contextmanager
def loops_as_derived():
    """Within the block, every :class:`~sim.engine.simulator.Simulator` built without an
    explicit ``regroup`` runs the model as derived, as the C does (the studies' own ones
    included)."""
    import sim.engine.simulator as simulator

    saved = simulator.default_regroup
    simulator.default_regroup = lambda model: False
    try:
        yield
    finally:
        simulator.default_regroup = saved

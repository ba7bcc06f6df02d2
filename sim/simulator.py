"""Run the compiled closed loop: one run, or a batch of runs in one call.

A :class:`Simulator` holds one designed controller on one model for one step
and horizon. Its horizon function is the C of :mod:`sim.driver` (compiled and
cached by :mod:`sim.compiled`) or, without a compiler, ``sim.engine.build_run``
in the CasADi virtual machine; both have the same inputs and outputs.
"""
from __future__ import annotations

import hashlib
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.compiled import find_compiler, load_or_build
from sim.driver import write_horizon_source
from sim.engine import SimulationSettings, build_init, build_run, build_step

__all__ = ["Trajectory", "Simulator", "SimulationDiverged", "first_divergence", "BACKENDS"]

BACKENDS = ("auto", "vm")
_ENGINE_SOURCES = [Path(__file__).with_name(name) for name in ("engine.py", "integrators.py",
                                                                "driver.py")]


class SimulationDiverged(RuntimeError):
    """A run left the divergence bound; the message names controller, case and time."""

    def __init__(self, controller: str, case: str, time: float, bound: float):
        self.controller, self.case, self.time, self.bound = controller, case, time, bound
        super().__init__(f"{controller} diverged in case {case} at t = {time:.4f} s "
                         f"(|q| or |dq| above {bound:g}, or not finite)")


@dataclass(frozen=True)
class Trajectory:
    """One simulated run.

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample times ``k dt`` (s).
    x : ndarray (N+1, 2n)
        States ``[q, dq]`` (rad, rad/s) at the sample times.
    u : ndarray (N, n)
        Torques (N m); ``u[k]`` is held on ``[t[k], t[k+1])``.
    xi : ndarray (N+1, n_xi)
        The controller's integrator states.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    xi: np.ndarray

    @property
    def n(self) -> int:
        return self.u.shape[1]

    @property
    def q(self) -> np.ndarray:
        return self.x[:, : self.n]

    @property
    def dq(self) -> np.ndarray:
        return self.x[:, self.n:]


def first_divergence(traj: Trajectory, bound: float) -> float | None:
    """Time of the first sample with a non-finite state or ``|x_i| > bound``, else None."""
    if max(traj.x.max(), -traj.x.min()) <= bound:  # also False for NaN: fast path for a good run
        return None
    peak = np.abs(traj.x).max(axis=1)  # NaN propagates through max
    hits = np.flatnonzero(~(peak <= bound))
    return float(traj.t[hits[0]]) if hits.size else None


def _engine_hash() -> str:
    digest = hashlib.sha256()
    for path in _ENGINE_SOURCES:
        digest.update(path.read_bytes())
    return digest.hexdigest()


class Simulator:
    """The closed loop of ``controller`` on ``model`` for ``settings``, ready to run.

    Parameters
    ----------
    model : sim.model.Model
        Plant; its parameters ``model.p`` are the default plant parameters.
    controller : sim.controllers.base.Controller
        Designed control law.
    settings : SimulationSettings
    backend : {"auto", "vm"}
        ``"auto"`` compiles (cached) when a C compiler exists, else uses the VM.
    cache : path, optional
        Cache folder (default :func:`sim.compiled.cache_dir`).
    runtime_gains : bool
        Make the controller's gains an input (``theta`` of :meth:`simulate`), so that
        one compiled code serves any gains; default: bake them in.
    exogenous : bool
        Accept per-step measurement noise and torque samples (``w`` of :meth:`simulate`).
    """

    def __init__(self, model, controller, settings: SimulationSettings, *,
                 backend: str = "auto", cache: Path | None = None, runtime_gains: bool = False,
                 exogenous: bool = False):
        if backend not in BACKENDS:
            raise ValueError(f"backend {backend!r}; choose from {list(BACKENDS)}")
        self.model, self.controller, self.settings = model, controller, settings
        self.runtime_gains, self.exogenous = runtime_gains, exogenous
        step = build_step(model, controller, settings.dt, runtime_gains, exogenous)
        init = build_init(model, controller, runtime_gains)
        name = f"run_{controller.name}"

        if backend == "auto" and find_compiler() is None:
            print(f"armctl: no C compiler found; running {name} in the CasADi virtual machine "
                  "(slower)", file=sys.stderr)
            backend = "vm"
        if backend == "vm":
            self.function = build_run(model, controller, settings, step=step, init=init,
                                      name=name, exogenous=exogenous)
            self.backend = "vm"
        else:
            # step and init hold the model, the law, its gains and dt; the horizon's
            # shape is fixed by the step count and the engine's source
            key = [step.serialize(), init.serialize(), settings.steps, _engine_hash()]

            def write_source(path):
                write_horizon_source(path, name, step, init, settings.steps, model.n)

            self.function, self.backend = load_or_build(name, key, write_source, cache)
        self.t = np.arange(settings.steps + 1) * settings.dt

    def _inputs(self, x0, r, p, d, theta) -> list:
        """The run function's inputs but ``w``, defaults filled in."""
        n = self.model.n
        p = self.model.p if p is None else np.asarray(p, dtype=float)
        d = np.zeros(4 * n) if d is None else np.asarray(d, dtype=float)
        if not self.runtime_gains:
            if theta is not None:
                raise ValueError("theta needs a Simulator built with runtime_gains=True")
            theta = np.zeros(0)
        elif theta is None:
            theta = self.controller.gain_vector()
        return [np.asarray(x0, dtype=float), p, np.asarray(r, dtype=float), d,
                np.asarray(theta, dtype=float)]

    def _exogenous(self, w) -> list:
        """``[w]`` as (N, 3n), C-ordered = CasADi's column-major (3n, N); [] without exogenous."""
        if not self.exogenous:
            if w is not None:
                raise ValueError("w needs a Simulator built with exogenous=True")
            return []
        shape = (self.settings.steps, 3 * self.model.n)
        w = np.zeros(shape) if w is None else np.asarray(w, dtype=float)
        if w.shape != shape:
            raise ValueError(f"w must have shape {shape} (steps, [n_q, n_dq, tau]), got {w.shape}")
        return [w]

    def _evaluate(self, inputs) -> Trajectory:
        """Evaluate through a CasADi FunctionBuffer into preallocated arrays (no copies).

        CasADi is column-major: its (nz, N) output is a C-ordered (N, nz) array,
        written here into rows 1..N of ``z`` while ``z0`` fills row 0.
        """
        N, n = self.settings.steps, self.model.n
        z = np.empty((N + 1, 1 + 2 * n + self.controller.n_states))
        u = np.empty((N, n))
        buffer, evaluate = self.function.buffer()
        args = [np.ascontiguousarray(a, dtype=float) for a in inputs]
        for i, a in enumerate(args):
            buffer.set_arg(i, memoryview(a))
        for j, out in enumerate((z[0], z[1:], u)):
            buffer.set_res(j, memoryview(out))
        evaluate()
        return Trajectory(t=self.t, x=z[:, 1:1 + 2 * n], u=u, xi=z[:, 1 + 2 * n:])

    def simulate(self, x0, r, p=None, d=None, theta=None, w=None) -> Trajectory:
        """One run from ``x0`` (2n,) with references ``r`` (4n,), plant parameters
        ``p`` (default: the model's), disturbance ``d`` (4n,, default none), with
        runtime gains the gain vector ``theta`` (default: the controller's), and with
        exogenous inputs ``w`` (N, 3n): per step noise on q, on dq and a torque."""
        return self._evaluate(self._inputs(x0, r, p, d, theta) + self._exogenous(w))

    def simulate_batch(self, x0, r, p=None, d=None, theta=None, *, w=None, reduce=None,
                       threads: int = 2) -> list:
        """K runs, spread over ``threads`` threads; returns one result per run, in order.

        Each argument is either one vector (shared by all runs) or an array with
        one row per run; K is the largest number of rows. ``w(k)``, if given (needs
        ``exogenous``), makes run k's (N, 3n) noise inside the worker, so that K
        noise records never coexist. ``reduce(k, trajectory)``,
        if given, turns each trajectory into its result inside the worker, so a
        sweep keeps summaries, not K trajectories. The compiled code releases the
        GIL, so threads run on separate cores.
        """
        args = [np.atleast_2d(np.asarray(a, dtype=float)) for a in self._inputs(x0, r, p, d, theta)]
        K = max(a.shape[0] for a in args)
        for a in args:
            if a.shape[0] not in (1, K):
                raise ValueError(f"batch inputs must have 1 or {K} rows, got {a.shape[0]}")

        def one(k: int):
            inputs = [a[0] if a.shape[0] == 1 else a[k] for a in args]
            traj = self._evaluate(inputs + self._exogenous(None if w is None else w(k)))
            return traj if reduce is None else reduce(k, traj)

        if threads <= 1 or K == 1:
            return [one(k) for k in range(K)]
        with ThreadPoolExecutor(max_workers=threads) as pool:
            return list(pool.map(one, range(K)))

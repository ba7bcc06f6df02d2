"""Run the compiled closed loop: one run, or a batch of runs in one call.

A :class:`Simulator` holds one designed controller on one model for one step
and horizon. Its horizon function is the C of :mod:`sim.engine.driver` (compiled
and cached by :mod:`sim.engine.cache`) or, without a compiler, the ``mapaccum``
form of :func:`sim.engine.graph.build_run` in the CasADi virtual machine; both
have the inputs and outputs of one :class:`~sim.engine.layout.RunLayout`.
"""
from __future__ import annotations

import hashlib
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Literal, get_args

import numpy as np

from sim.engine.cache import find_compiler, load_or_build
from sim.engine.driver import write_horizon_source
from sim.engine.graph import build_init, build_run, build_step, run_layout
from sim.engine.layout import RUN_OUTPUTS
from sim.engine.settings import SimulationSettings
from sim.engine.trajectory import Trajectory, run_status

__all__ = ["Simulator", "EngineMode", "ENGINE_MODES"]

#: Requested engine: ``"auto"`` compiles (cached) when a C compiler exists, else
#: falls back to the VM; ``"vm"`` always runs the CasADi virtual machine.
EngineMode = Literal["auto", "vm"]
ENGINE_MODES: tuple[str, ...] = get_args(EngineMode)

_ENGINE_DIR = Path(__file__).resolve().parent


def _engine_hash() -> str:
    """SHA-256 over the engine package's sources: they shape the generated horizon."""
    digest = hashlib.sha256()
    for path in sorted(_ENGINE_DIR.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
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
    mode : {"auto", "vm"}
        ``"auto"`` compiles (cached) when a C compiler exists, else uses the VM.
    cache : path, optional
        Cache folder (default :func:`sim.engine.cache.cache_dir`).
    runtime_gains : bool
        Make the controller's gains an input (``theta`` of :meth:`simulate`), so that
        one compiled code serves any gains; default: bake them in.
    exogenous : bool
        Accept per-step measurement noise and torque samples (``w`` of :meth:`simulate`).

    Attributes
    ----------
    backend : {"compiled", "vm"}
        What runs: the compiled C loop or the CasADi virtual machine.
    cache_hit : bool
        Whether the compiled library came from the cache (False when built now or VM).
    layout : sim.engine.layout.RunLayout
        Names and shapes of the run's inputs and outputs.

    Examples
    --------
    >>> from sim.model import load_model
    >>> from sim.scenarios import paper_cases
    >>> from sim.study.runner import design_controller
    >>> from sim.study.variants import resolve_variant
    >>> model = load_model("arm2")
    >>> ismc = design_controller("ismc", model, resolve_variant("paper"))
    >>> sim = Simulator(model, ismc, SimulationSettings(dt=1e-3, duration=1.0))
    >>> case = paper_cases()["I"]
    >>> traj = sim.simulate(case.x0, case.reference_vector())
    >>> traj.q.shape, traj.u.shape, traj.status.completed
    ((1001, 2), (1000, 2), True)
    """

    def __init__(self, model, controller, settings: SimulationSettings, *,
                 mode: EngineMode = "auto", cache: Path | None = None, runtime_gains: bool = False,
                 exogenous: bool = False):
        if mode not in ENGINE_MODES:
            raise ValueError(f"mode {mode!r}; choose from {list(ENGINE_MODES)}")
        self.model, self.controller, self.settings = model, controller, settings
        self.runtime_gains, self.exogenous = runtime_gains, exogenous
        self.layout = run_layout(model, controller, runtime_gains, exogenous)
        step = build_step(model, controller, settings.dt, runtime_gains, exogenous)
        init = build_init(model, controller, runtime_gains)
        name = f"run_{controller.name}"

        if mode == "auto" and find_compiler() is None:
            warnings.warn(f"no C compiler found; running {name} in the CasADi virtual machine "
                          "(slower)", RuntimeWarning, stacklevel=2)
            mode = "vm"
        self.cache_hit = False
        if mode == "vm":
            self.function = build_run(model, controller, settings, step=step, init=init,
                                      name=name, exogenous=exogenous)
            self.backend = "vm"
        else:
            # step and init hold the model, the law, its gains and dt; the horizon's
            # shape is fixed by the step count and the engine's source
            key = [step.serialize(), init.serialize(), settings.steps, _engine_hash()]

            def write_source(path):
                write_horizon_source(path, name, step, init, settings.steps, self.layout)

            self.function, origin = load_or_build(name, key, write_source, cache)
            self.backend, self.cache_hit = "compiled", origin == "cached"
        self.t = np.arange(settings.steps + 1) * settings.dt

    def _inputs(self, x0, r, p, d, theta) -> dict:
        """Every run input but ``w``, by name, defaults filled in."""
        if not self.runtime_gains:
            if theta is not None:
                raise ValueError("theta needs a Simulator built with runtime_gains=True")
            theta = np.zeros(0)
        elif theta is None:
            theta = self.controller.gain_vector()
        return {"x0": x0, "p": self.model.p if p is None else p, "r": r,
                "d": np.zeros(self.layout.port("d").rows) if d is None else d, "theta": theta}

    def _with_exogenous(self, inputs: dict, w) -> dict:
        """``inputs`` plus ``w`` as (N, 3n), C-ordered = CasADi's column-major (3n, N);
        zeros if None. Without ``exogenous`` a ``w`` is refused."""
        if not self.exogenous:
            if w is not None:
                raise ValueError("w needs a Simulator built with exogenous=True")
            return inputs
        rows = self.layout.port("w").rows
        return {**inputs, "w": np.zeros((self.settings.steps, rows)) if w is None else w}

    def _evaluate(self, inputs: dict) -> Trajectory:
        """Evaluate through a CasADi FunctionBuffer into preallocated arrays (no copies).

        CasADi is column-major: its (nz, N) output is a C-ordered (N, nz) array,
        written here into rows 1..N of ``z`` while ``z0`` fills row 0.
        """
        N, sample = self.settings.steps, self.layout.sample
        z = np.empty((N + 1, sample.size))
        u = np.empty((N, self.model.n))
        buffer, evaluate = self.function.buffer()
        args = self.layout.ordered(inputs, N)
        for i, a in enumerate(args):
            buffer.set_arg(i, memoryview(a))
        outputs = {"z0": z[0], "z": z[1:], "u": u}
        for j, key in enumerate(RUN_OUTPUTS):
            buffer.set_res(j, memoryview(outputs[key]))
        evaluate()
        x = z[:, sample.slice("x")]
        status = run_status(self.t, x, self.settings.divergence_bound)
        return Trajectory(t=self.t, x=x, u=u, xi=z[:, sample.slice("xi")], dt=self.settings.dt,
                          status=status)

    def simulate(self, x0, r, p=None, d=None, theta=None, w=None) -> Trajectory:
        """One run.

        Parameters
        ----------
        x0 : array_like (2n,)
            Initial state ``[q, dq]`` (rad, rad/s).
        r : array_like (4n,)
            References, ``[offset, amplitude, omega, phase]`` per link (:data:`sim.engine.layout.REFERENCE`).
        p : array_like, optional
            Plant parameters in manifest order (default: the model's).
        d : array_like (4n,), optional
            Torque disturbance, ``[step, t_on, sine, omega]`` per joint (:data:`sim.engine.layout.DISTURBANCE`, default none).
        theta : array_like, optional
            With ``runtime_gains``: the gain vector (default: the controller's).
        w : array_like (N, 3n), optional
            With ``exogenous``: per step noise on q (rad), on dq (rad/s) and a torque (N m).
        """
        return self._evaluate(self._with_exogenous(self._inputs(x0, r, p, d, theta), w))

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
        rows = {k: np.atleast_2d(np.asarray(v, dtype=float))
                for k, v in self._inputs(x0, r, p, d, theta).items()}
        K = max(a.shape[0] for a in rows.values())
        for name, a in rows.items():
            if a.shape[0] not in (1, K):
                raise ValueError(f"batch input {name} must have 1 or {K} rows, got {a.shape[0]}")
        if w is not None and not self.exogenous:
            raise ValueError("w needs a Simulator built with exogenous=True")

        def one(k: int):
            inputs = {name: a[0] if a.shape[0] == 1 else a[k] for name, a in rows.items()}
            traj = self._evaluate(self._with_exogenous(inputs, None if w is None else w(k)))
            return traj if reduce is None else reduce(k, traj)

        if threads <= 1 or K == 1:
            return [one(k) for k in range(K)]
        with ThreadPoolExecutor(max_workers=threads) as pool:
            return list(pool.map(one, range(K)))

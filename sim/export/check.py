"""``armctl export --check``: build the harness, run it, compare it with the engine's run.

The harness (:mod:`sim.export.harness`) is built with its Makefile and the engine's
compiler (:func:`sim.engine.backends.cache.find_compiler`), run for the spec's horizon, and
its CSV compared with :class:`sim.engine.simulator.Simulator`'s run of the same designed law,
model, profile and scenario: the states ``x = [q, dq]`` at every sample ``k = 0 .. N`` and
the applied torques over every step ``k = 0 .. N-1``. Bit for bit means every number equal;
the relative difference of a signal is ``max |a - b| / max(max |b|, tiny)`` over the run, per
signal group (q, dq, tau).
"""
from __future__ import annotations

import dataclasses
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armctl.base.interrupts import run_child
from sim.engine.backends.cache import find_compiler
from sim.engine.simulator import Simulator

__all__ = ["CheckResult", "check_export", "build_harness", "read_harness_csv", "compare",
           "tools_problem"]

#: Agreement the acceptance allows where operation order cannot match: relative, over the run.
RELATIVE_TOLERANCE = 1e-12


@dataclass(frozen=True)
class CheckResult:
    """The harness against the engine.

    Attributes
    ----------
    steps : int
        Steps compared (``N``; states at ``N + 1`` samples, torques over ``N`` steps).
    max_abs, max_rel : dict
        ``{"q": ..., "dq": ..., "tau": ...}``: the largest absolute difference (rad, rad/s,
        N m) and the relative one (see the module docstring).
    bitwise : bool
        Every number equal.
    diverged_at : float or None
        Where the engine's run diverged and stopped (s), if it did.
    """

    steps: int
    max_abs: dict
    max_rel: dict
    bitwise: bool
    diverged_at: float | None = None

    @property
    def within_tolerance(self) -> bool:
        """Bit for bit, or every relative difference at most :data:`RELATIVE_TOLERANCE`."""
        return self.bitwise or max(self.max_rel.values()) <= RELATIVE_TOLERANCE

    def summary(self) -> str:
        """One line: bit for bit, or the largest differences."""
        head = f"harness vs engine over {self.steps} steps: "
        if self.diverged_at is not None:
            head = (f"harness vs engine over the {self.steps} steps before the engine's run "
                    f"diverged (t = {self.diverged_at:.4g} s): ")
        if self.bitwise:
            return head + "bit for bit (every q, dq and tau equal)"
        parts = ", ".join(f"{k} {self.max_abs[k]:.3g} ({self.max_rel[k]:.3g} rel)"
                          for k in self.max_abs)
        return head + f"not bit for bit; max |difference| {parts}"

    def as_dict(self) -> dict:
        return {"steps": self.steps, "bitwise": self.bitwise, "max_abs": self.max_abs,
                "max_rel": self.max_rel, "engine_diverged_at": self.diverged_at}


def tools_problem() -> str | None:
    """Why the harness cannot be built here (no C compiler, no make), else None."""
    if find_compiler() is None:
        return "needs a C compiler (gcc, cc or $CC) to build the harness"
    if shutil.which("make") is None:
        return "needs make to build the harness with its Makefile"
    return None


def build_harness(folder: Path, compiler: str | None = None, target: str = "harness") -> None:
    """``make -C folder CC=compiler target``; raise RuntimeError with the compiler's first
    error line if it fails."""
    compiler = compiler or find_compiler()
    done = run_child(["make", "-s", "-C", str(folder), f"CC={compiler}", target])
    if done.returncode != 0:
        first = next((line for line in (done.stderr + done.stdout).splitlines()
                      if "error" in line), (done.stderr or done.stdout).strip()[:300])
        raise RuntimeError(f"building the harness in {folder} failed: {first}")


def read_harness_csv(path: Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(x (N+1, 2n), tau (N+1, n))`` of a harness CSV (``t, q, dq, tau`` per row)."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return data[:, 1: 1 + 2 * n], data[:, 1 + 2 * n: 1 + 3 * n]


def compare(x, tau, x_ref, tau_ref) -> CheckResult:
    """The :class:`CheckResult` of states ``x`` (N+1, 2n) and torques ``tau`` (N or more,
    n) against the reference run's ``x_ref`` and ``tau_ref`` (N, n)."""
    n = tau_ref.shape[1]
    steps = tau_ref.shape[0]
    pairs = {"q": (x[: steps + 1, :n], x_ref[:, :n]), "dq": (x[: steps + 1, n:], x_ref[:, n:]),
             "tau": (tau[:steps], tau_ref)}
    max_abs, max_rel = {}, {}
    for key, (a, b) in pairs.items():
        diff = float(np.max(np.abs(a - b))) if a.size else 0.0
        scale = max(float(np.max(np.abs(b))) if b.size else 0.0, np.finfo(float).tiny)
        max_abs[key], max_rel[key] = diff, diff / scale
    bitwise = all(np.array_equal(a, b) for a, b in pairs.values())
    return CheckResult(steps=steps, max_abs=max_abs, max_rel=max_rel, bitwise=bitwise)


def engine_run(export):
    """The engine's run of an :class:`~sim.export.write.Export`'s law, model, profile and
    scenario (the compiled loop; the VM without a compiler)."""
    spec = export.spec
    sim = Simulator(spec.model, export.controller, spec.settings, hardware=spec.profile,
                    reference_stream=spec.scenario.streamed)
    return sim.simulate(spec.scenario.x0, spec.scenario)


def check_export(export, folder: Path, compiler: str | None = None) -> CheckResult:
    """Build and run the harness of ``export`` in ``folder`` (``harness.csv``) and compare
    it with the engine's run; raise RuntimeError if the build or the run fails."""
    folder = Path(folder)
    build_harness(folder, compiler)
    done = run_child([str(folder / "harness"), str(folder / "harness.csv")], cwd=folder)
    if done.returncode != 0:
        raise RuntimeError(f"the harness in {folder} failed (exit {done.returncode}): "
                           f"{done.stderr.strip()[:300]}")
    x, tau = read_harness_csv(folder / "harness.csv", export.functions.n)
    run = engine_run(export)
    result = compare(x, tau, run.x, run.u)
    if not run.status.completed:
        result = dataclasses.replace(result, diverged_at=run.status.diverged_at)
    return result

"""``python -m bench.lean_c``: the engine against the leanest hand-written C of the 2-link arm.

Issue 26, item 1. Two scalar C baselines of the same closed loop (the paper's 2-link arm,
each of ISMC, LQRT and OISMC, the paper's three cases, dt = 1e-4 s, RK4, the torque held
over the step):

- **lean** (``bench/c/lean_arm2.c``): written for speed - the arm folded into five
  constants, closed-form M^-1, one ``sincos`` per joint angle per stage shared by the plant
  and the law, hoisted constants, OISMC's integrand folded into one matrix; ``lean_run``
  accumulates MSE's and ECI's sums only, ``lean_run_measured`` (the same loop) every measure
  the engine keeps (the acceptance's baseline: measures on both sides);
- **engine order** (``bench/c/closed_loop.c``, :class:`bench.baselines.c_loop.CLoop`): the
  loop as derived, in the engine's operation order, equal to the engine built with
  ``regroup=False`` bit for bit, with every measure the study keeps (the anchor
  ``python -m bench`` uses).

Each is built with ``-O2`` and with ``-O3 -march=native`` and the faster kept (per law).
The engine is the study's :class:`~sim.engine.simulator.Simulator` (``run(..., record=False)``:
its measures accumulate in the loop) as the study builds it, which on this arm regroups the
plant's arithmetic (:func:`sim.engine.graph.default_regroup`, :mod:`sim.engine.collect`), the
same loop with the measures left out (:func:`bench.targets.kernel.engine_without_measures`),
and the loop as derived (``regroup=False``: the model's expressions as CasADi generated them,
what the engine computed before it regrouped; every measure of the study's loop is held
against that loop's, :data:`REGROUPED_TOLERANCE`). Every method runs the three cases of
a law once per round; rounds are interleaved (the order rotates), times are this thread's CPU
time (``time.thread_time``: ``clock_gettime(CLOCK_THREAD_CPUTIME_ID)``), best of the rounds,
per RK4 step. The machine is shared: only ratios within this run mean anything, and the load
average is recorded beside them.

Agreement: the lean C is held against the engine on every run (trajectory kept): the largest
difference of q over the run and the relative difference of MSE and ECI, against
:data:`TOLERANCE`. It is not bit for bit (other operation order, fused multiply-adds with
``-march=native``), so the tolerance is of rounding, well above it (1e-9 against about
1e-15): a switching law (ISMC, OISMC) whose ``sign(s)`` flipped at a step where ``s`` is
within rounding of 0 would exceed it, and the report would say so.
"""
from __future__ import annotations

import argparse
import ctypes
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bench.published import results_path

__all__ = ["LEAN_SOURCE", "FLAGS", "LIMIT", "TOLERANCE", "REGROUPED_TOLERANCE",
           "MEASURED_TOLERANCE", "LeanLoop", "lean_run_like", "lean_measured_like", "agreement",
           "measures_agreement", "run", "format_report", "main"]

HERE = Path(__file__).resolve().parent
LEAN_SOURCE = HERE / "c" / "lean_arm2.c"
DEFAULT_OUT = HERE / "lean_c_results.json"
#: The two builds compared; the faster one is the baseline.
FLAGS = {"-O2": ("-O2",), "-O3 -march=native": ("-O3", "-march=native")}
LAWS = ("ismc", "lqrt", "oismc")
#: Agreement of the lean C with the engine (trajectory kept, every case, 10 s): the largest
#: |q_C - q_engine| (rad) and relative difference of MSE and ECI per link. Rounding alone
#: gives about 1e-15 over 10 s; one flipped ``sign(s)`` (a switch within rounding of 0)
#: moves q by about delta/M dt^2, 1e-8 rad or more, and fails the check rather than hiding.
TOLERANCE = {"q_rad": 1e-9, "mse_relative": 1e-9, "eci_relative": 1e-9}
#: The regrouped loop against the loop as derived (every case, 10 s): every measure of the run
#: within 1e-12 relative, and the steady-state errors (angles of about 1e-6 rad, each the
#: difference of two angles of about 0.8 rad) within 1e-15 rad, their rounding.
REGROUPED_TOLERANCE = {"measure_relative": 1e-12, "steady_state_error_rad": 1e-15}
#: The lean C with every measure against the engine (every case, 10 s): every measure within
#: 1e-9 relative (rounding gives about 1e-13; one count of a chattering measure more or less
#: is 1e-5 of about 1e5, and fails it), the steady-state errors within 1e-12 rad.
MEASURED_TOLERANCE = {"measure_relative": 1e-9, "steady_state_error_rad": 1e-12}
#: Issue 26's acceptance: the ISMC kernel at most this many times the lean C per step, the
#: same measures on both sides (LQRT and OISMC are reported the same way).
LIMIT = 1.3
_dptr = ctypes.POINTER(ctypes.c_double)
#: The engine's accumulators per run (:mod:`sim.engine.online_metrics`)
N_ACC = 33


def _log(message: str) -> None:
    print(f"[bench.lean_c] {message}", file=sys.stderr, flush=True)


@dataclass
class LeanRun:
    """One run of the lean C: ``e2``, ``u2`` (2,) sums, final ``x`` (4,) and ``xi`` (2,),
    and if recorded ``x`` (N+1, 4) rad, rad/s and ``u`` (N, 2) N m."""

    e2: np.ndarray
    u2: np.ndarray
    x_end: np.ndarray
    xi_end: np.ndarray
    x: np.ndarray | None = None
    u: np.ndarray | None = None


class LeanLoop:
    """``bench/c/lean_arm2.c`` compiled with ``flags`` into a temporary folder (removed by
    :meth:`close`) and loaded with ctypes."""

    def __init__(self, flags=("-O2",), compiler: str = "gcc"):
        path = shutil.which(compiler)
        if path is None:
            raise RuntimeError(f"C compiler {compiler!r} not found")
        self.flags = tuple(flags)
        self._tmp = tempfile.mkdtemp(prefix="bench-lean-")
        lib = Path(self._tmp) / "lean_arm2.so"
        self.command = " ".join([compiler, *self.flags, "-shared", "-fPIC",
                                 "bench/c/lean_arm2.c", "-lm"])
        subprocess.run([path, *self.flags, "-shared", "-fPIC", str(LEAN_SOURCE), "-o", str(lib),
                        "-lm"], check=True, capture_output=True, text=True)
        self._lib = ctypes.CDLL(str(lib))
        d = _dptr
        self._lib.lean_run.argtypes = [ctypes.c_int, d, d, d, d, d, ctypes.c_long,
                                       ctypes.c_double, d, d, d]
        self._lib.lean_run.restype = ctypes.c_long
        self._lib.lean_run_measured.argtypes = [ctypes.c_int, d, d, d, d, d, d, ctypes.c_long,
                                                ctypes.c_double, d]
        self._lib.lean_run_measured.restype = ctypes.c_long

    def close(self) -> None:
        shutil.rmtree(self._tmp, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def run(self, law: int, x0, p, pn, r, gains, steps: int, dt: float,
            record: bool = False) -> LeanRun:
        """``steps`` RK4 steps of law ``law`` (0 ISMC, 1 LQRT, 2 OISMC; see lean_arm2.c)."""
        arrays = [np.ascontiguousarray(a, dtype=float) for a in (x0, p, pn, r, gains)]
        for a, size, name in zip(arrays[:4], (4, 6, 6, 8), ("x0", "p", "pn", "r")):
            if a.size != size:
                raise ValueError(f"{name}: expected {size} numbers, got {a.size}")
        out = np.empty(10)
        x = np.empty((steps + 1, 4)) if record else None
        u = np.empty((steps, 2)) if record else None
        ptr = lambda a: None if a is None else a.ctypes.data_as(_dptr)  # noqa: E731
        taken = self._lib.lean_run(law, *(ptr(a) for a in arrays), steps, dt, ptr(out), ptr(x),
                                   ptr(u))
        if taken < 0:
            raise ValueError("the lean C rejected its arguments")
        return LeanRun(out[0:2], out[2:4], out[4:8], out[8:10], x, u)

    def run_measured(self, law: int, x0, p, pn, r, gains, m, steps: int,
                     dt: float) -> tuple[int, np.ndarray]:
        """The same loop with every measure the engine keeps: ``(steps taken, acc)``, the
        engine's 33 accumulators (``m`` its metric settings: tail start, max-error start,
        bound)."""
        arrays = [np.ascontiguousarray(a, dtype=float) for a in (x0, p, pn, r, gains, m)]
        acc = np.empty(N_ACC)
        ptr = lambda a: a.ctypes.data_as(_dptr)  # noqa: E731
        taken = self._lib.lean_run_measured(law, *(ptr(a) for a in arrays), steps, dt, ptr(acc))
        if taken < 0:
            raise ValueError("the lean C rejected its arguments")
        return int(taken), acc


def lean_run_like(loop: LeanLoop, law, simulator, inputs: dict, record: bool = False) -> LeanRun:
    """The run ``simulator.run(inputs)`` makes, in the lean C (law a
    :class:`bench.baselines.laws.Law`; ideal hardware, no disturbance, no noise)."""
    from bench.baselines.c_loop import gain_vector

    st = simulator.settings
    return loop.run(LAWS.index(law.name), inputs["x0"], inputs["p"], law.pn, inputs["r"],
                    gain_vector(law), st.steps, st.dt, record=record)


def lean_measured_like(loop: LeanLoop, law, simulator, inputs: dict):
    """The run ``simulator.run(inputs)`` makes, in the lean C with every measure: its
    :class:`~sim.core.metrics.RunMetrics`, from the engine's own ``finalize``."""
    from bench.baselines.c_loop import gain_vector
    from sim.engine.online_metrics import finalize

    st = simulator.settings
    taken, acc = loop.run_measured(LAWS.index(law.name), inputs["x0"], inputs["p"], law.pn,
                                   inputs["r"], gain_vector(law), inputs["m"], st.steps, st.dt)
    return finalize(acc, simulator.model.n, taken, st.dt, inputs["r"], st.divergence_bound)


def _relative(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


def agreement(engine_traj, lean: LeanRun, dt: float) -> dict:
    """The lean run against the engine's: max |dq| (rad), MSE and ECI relative differences,
    each beside :data:`TOLERANCE` and a verdict."""
    steps = len(lean.u)
    dq = float(np.max(np.abs(engine_traj.x[:, :2] - lean.x[:, :2])))
    mse = _relative(lean.e2 / (steps + 1), engine_traj.metrics.mse)
    eci = _relative(lean.u2 * dt, engine_traj.metrics.eci)
    out = {"max_abs_dq_rad": dq, "mse_relative": mse, "eci_relative": eci}
    out["within_tolerance"] = bool(dq <= TOLERANCE["q_rad"] and mse <= TOLERANCE["mse_relative"]
                                   and eci <= TOLERANCE["eci_relative"])
    return out


def _measures(metrics) -> dict:
    """Every number of a run's measures, by dotted name (``step.link1.overshoot``, ...)."""
    import dataclasses

    out = {}

    def walk(value, name):
        if dataclasses.is_dataclass(value):
            value = dataclasses.asdict(value)
        if isinstance(value, dict):
            for key, item in value.items():
                walk(item, f"{name}.{key}" if name else str(key))
        elif (isinstance(value, (int, float, np.ndarray, list, tuple))
              and not isinstance(value, bool)):
            array = np.asarray(value)
            if array.dtype.kind in "fi":
                out[name] = array.astype(float)
    walk(metrics, "")
    return out


def measures_agreement(reference, other, tol: dict = REGROUPED_TOLERANCE) -> dict:
    """Every measure of ``other``'s run against ``reference``'s (two
    :class:`~sim.core.metrics.RunMetrics`): the largest relative difference (where the
    reference's value is not 0), the largest absolute one of the steady-state errors (rad),
    the measure it was on, and the verdict against ``tol`` (:data:`REGROUPED_TOLERANCE` for
    the regrouped loop against the loop as derived, :data:`MEASURED_TOLERANCE` for the lean
    C against the engine)."""
    a, b = _measures(reference), _measures(other)
    worst, where, ess = 0.0, None, 0.0
    for name, x in a.items():
        y = b[name]
        if not np.array_equal(np.isfinite(x), np.isfinite(y)):
            return {"measure_relative": float("inf"), "measure": name,
                    "steady_state_error_rad": float("inf"), "within_tolerance": False}
        keep = np.isfinite(x)
        if "steady_state_error" in name:
            ess = max(ess, float(np.max(np.abs(x[keep] - y[keep]), initial=0.0)))
            continue
        nonzero = keep & (x != 0)
        rel = float(np.max(np.abs(x[nonzero] - y[nonzero]) / np.abs(x[nonzero]), initial=0.0))
        if not np.array_equal(x[keep & (x == 0)], y[keep & (x == 0)]):
            rel = float("inf")
        if rel > worst:
            worst, where = rel, name
    return {"measure_relative": worst, "measure": where, "steady_state_error_rad": ess,
            "within_tolerance": bool(worst <= tol["measure_relative"]
                                     and ess <= tol["steady_state_error_rad"])}


def run(duration: float = 10.0, rounds: int = 5, dt: float = 1e-4, cache=None) -> dict:
    """Everything in the module docstring; returns the results (JSON-ready)."""
    from bench.baselines.c_loop import STUDY, CLoop, gain_vector
    from bench.study import load_study
    from bench.targets.kernel import engine_without_measures
    from bench.timing import interleaved
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator

    load_before = os.getloadavg()
    study = load_study()
    settings = SimulationSettings(dt=dt, duration=duration)
    N = settings.steps
    lean = {label: LeanLoop(flags) for label, flags in FLAGS.items()}
    order = {label: CLoop(flags, STUDY)
             for label, flags in FLAGS.items()}
    try:
        sims, bare, derived, inputs, tasks, checks, regrouped, measured = ({} for _ in range(8))
        for name in LAWS:
            ctl, law = study.controllers[name], study.laws[name]
            sims[name] = sim = Simulator(study.model, ctl, settings, cache=cache)
            bare[name] = engine_without_measures(study.model, ctl, settings, cache=cache)
            derived[name] = as_derived = Simulator(study.model, ctl, settings, cache=cache,
                                                   regroup=False)
            runs = [r for r in study.runs if r.controller == name]
            inputs[name] = ins = [sim.prepare(r.x0, r.r) for r in runs]
            gains = gain_vector(law)
            for r, i in zip(runs, ins):
                traj = sim.run(i)
                checks[r.label] = {label: agreement(traj, lean_run_like(loop, law, sim, i, True),
                                                    dt) for label, loop in lean.items()}
                measured[r.label] = {label: measures_agreement(
                    traj.metrics, lean_measured_like(loop, law, sim, i), MEASURED_TOLERANCE)
                    for label, loop in lean.items()}
                plain = as_derived.run(i)
                regrouped[r.label] = {"max_abs_dq_rad": float(np.max(np.abs(traj.x - plain.x))),
                                      **measures_agreement(plain.metrics, traj.metrics)}
            tasks[f"{name}: engine"] = (lambda s, ii: lambda: [s.run(i, record=False)
                                                               for i in ii])(sim, ins)
            tasks[f"{name}: engine, no measures"] = (lambda s, ii: lambda: [
                s.run(i, record=False) for i in ii])(bare[name], ins)
            tasks[f"{name}: engine, as derived"] = (lambda s, ii: lambda: [
                s.run(i, record=False) for i in ii])(as_derived, ins)
            for label, loop in lean.items():
                tasks[f"{name}: lean C {label}"] = (lambda lp, lw, s, ii: lambda: [
                    lean_run_like(lp, lw, s, i) for i in ii])(loop, law, sim, ins)
                tasks[f"{name}: lean C, every measure {label}"] = (lambda lp, lw, s, ii: lambda: [
                    lean_measured_like(lp, lw, s, i) for i in ii])(loop, law, sim, ins)
            for label, loop in order.items():
                tasks[f"{name}: engine-order C {label}"] = (lambda lp, lw, s, ii, g: lambda: [
                    lp.run_like(lw, s, i, gains=g) for i in ii])(loop, law, as_derived, ins,
                                                                 gains)
        _log(f"{len(tasks)} methods x {rounds} rounds of 3 cases x {duration:g} s")
        timed = interleaved(tasks, rounds)
        ns = {name: t["cpu"].best / (3 * N) * 1e9 for name, t in timed.items()}
        laws = {}
        for name in LAWS:
            row = {k.split(": ", 1)[1]: v for k, v in ns.items() if k.startswith(name + ":")}
            best_lean = min(FLAGS, key=lambda f: row[f"lean C {f}"])
            best_order = min(FLAGS, key=lambda f: row[f"engine-order C {f}"])
            best_measured = min(FLAGS, key=lambda f: row[f"lean C, every measure {f}"])
            lean_ns, order_ns = row[f"lean C {best_lean}"], row[f"engine-order C {best_order}"]
            measured_ns = row[f"lean C, every measure {best_measured}"]
            laws[name] = {"ns_per_step": row, "lean_flags": best_lean,
                          "engine_order_flags": best_order,
                          "lean_measured_flags": best_measured,
                          "engine_regroups": sims[name].options.regroup,
                          "engine_vs_lean_measured": row["engine"] / measured_ns,
                          "engine_derived_vs_lean_measured": row["engine, as derived"]
                          / measured_ns,
                          "engine_vs_lean": row["engine"] / lean_ns,
                          "engine_no_measures_vs_lean": row["engine, no measures"] / lean_ns,
                          "engine_vs_engine_order": row["engine"] / order_ns,
                          "engine_derived_vs_lean": row["engine, as derived"] / lean_ns,
                          "engine_derived_vs_engine_order": row["engine, as derived"] / order_ns,
                          "engine_order_vs_lean": order_ns / lean_ns,
                          "step_instructions": sims[name].step.n_instructions(),
                          "derived_step_instructions": derived[name].step.n_instructions()}
        ratio = laws["ismc"]["engine_vs_lean_measured"]
        return {"laws": laws, "agreement": checks, "tolerance": TOLERANCE,
                "acceptance": {"ismc_vs_lean_measured": ratio, "limit": LIMIT,
                               "verdict": "PASS" if ratio <= LIMIT else "FAIL"},
                "regrouped_agreement": regrouped, "regrouped_tolerance": REGROUPED_TOLERANCE,
                "measured_agreement": measured, "measured_tolerance": MEASURED_TOLERANCE,
                "measured_within_tolerance": all(c["within_tolerance"] for per in measured.values()
                                                 for c in per.values()),
                "regrouped_within_tolerance": all(c["within_tolerance"]
                                                  for c in regrouped.values()),
                "all_within_tolerance": all(c["within_tolerance"] for per in checks.values()
                                            for c in per.values()),
                "times_s": {name: t["cpu"].as_dict() for name, t in timed.items()},
                "duration_s": duration, "dt": dt, "steps_per_run": N, "rounds": rounds,
                "cases": list(study.scenarios), "clock": "thread CPU time, best round",
                "commands": {**{f"lean {k}": v.command for k, v in lean.items()},
                             **{f"engine order {k}": v.command for k, v in order.items()}},
                "load_average": {"before": list(load_before), "after": list(os.getloadavg())},
                "cpu_count": os.cpu_count()}
    finally:
        for loop in [*lean.values(), *order.values()]:
            loop.close()


def format_report(res: dict) -> str:
    lines = ["The engine against the leanest hand-written C (2-link arm, per RK4 step, thread CPU "
             "time, best round)",
             f"{len(res['cases'])} cases x {res['duration_s']:g} s at dt = {res['dt']:g} s, "
             f"{res['rounds']} interleaved rounds; load average "
             f"{res['load_average']['before'][0]:.2f} before, "
             f"{res['load_average']['after'][0]:.2f} after, {res['cpu_count']} cores",
             "engine: the study's loop (" + ", ".join(
                 f"{name} {'regrouped' if r['engine_regroups'] else 'as derived'}"
                 for name, r in res["laws"].items()) + "); as derived: regroup=False, the loop "
             "the engine-order C reproduces bit for bit",
             "law    engine  no meas.  as derived  lean C (flags)           engine-order C (flags)"
             "   engine/lean  (no meas.)  (as derived)  derived/order",
             "-----  ------  --------  ----------  -----------------------  -----------------------"
             "  -----------  ----------  ------------  -------------"]
    for name, r in res["laws"].items():
        ns = r["ns_per_step"]
        lean = f"{ns['lean C ' + r['lean_flags']]:.0f} ({r['lean_flags']})"
        order = f"{ns['engine-order C ' + r['engine_order_flags']]:.0f} ({r['engine_order_flags']})"
        lines.append(f"{name:<5}  {ns['engine']:>6.0f}  {ns['engine, no measures']:>8.0f}  "
                     f"{ns['engine, as derived']:>10.0f}  "
                     f"{lean:<23}  {order:<23}  {r['engine_vs_lean']:>10.2f}x  "
                     f"{r['engine_no_measures_vs_lean']:>9.2f}x  "
                     f"{r['engine_derived_vs_lean']:>11.2f}x  "
                     f"{r['engine_derived_vs_engine_order']:>12.2f}x")
    lines.append("ns per step; both flag sets of each C: " + "; ".join(
        f"{name} " + ", ".join(f"{k} {v:.0f}" for k, v in r["ns_per_step"].items() if "C" in k)
        for name, r in res["laws"].items()))
    tol = res["tolerance"]
    worst = {k: max(c[k] for per in res["agreement"].values() for c in per.values())
             for k in ("max_abs_dq_rad", "mse_relative", "eci_relative")}
    lines.append(f"lean C against the engine over {len(res['agreement'])} runs: max |dq| "
                 f"{worst['max_abs_dq_rad']:.1e} rad (tolerance {tol['q_rad']:g}), MSE "
                 f"{worst['mse_relative']:.1e}, ECI {worst['eci_relative']:.1e} relative "
                 f"(tolerance {tol['mse_relative']:g}): "
                 + ("within" if res["all_within_tolerance"] else "NOT within"))
    rg, rtol = res["regrouped_agreement"], res["regrouped_tolerance"]
    lines.append(f"the engine (regrouped) against the loop as derived over {len(rg)} runs: "
                 f"max |dq| {max(c['max_abs_dq_rad'] for c in rg.values()):.1e} rad, every "
                 f"measure {max(c['measure_relative'] for c in rg.values()):.1e} relative "
                 f"(tolerance {rtol['measure_relative']:g}), steady-state errors "
                 f"{max(c['steady_state_error_rad'] for c in rg.values()):.1e} rad (tolerance "
                 f"{rtol['steady_state_error_rad']:g}): "
                 + ("within" if res["regrouped_within_tolerance"] else "NOT within"))
    lines.append("the lean C keeps MSE's and ECI's sums only; the engine (each form) and the "
                 "engine-order C every measure of the study")
    lines += ["", "The same measures on both sides (issue 26's acceptance: engine/it <= 1.3x): "
              "the lean C with every measure the engine keeps",
              "law    lean C, every measure (flags)  engine/it  as derived/it",
              "-----  -----------------------------  ---------  -------------"]
    for name, r in res["laws"].items():
        flags = r["lean_measured_flags"]
        it = f"{r['ns_per_step']['lean C, every measure ' + flags]:.0f} ({flags})"
        lines.append(f"{name:<5}  {it:<29}  {r['engine_vs_lean_measured']:>8.2f}x  "
                     f"{r['engine_derived_vs_lean_measured']:>12.2f}x")
    acc = res["acceptance"]
    lines.append(f"ISMC kernel {acc['ismc_vs_lean_measured']:.2f}x the lean C with every measure "
                 f"(limit {acc['limit']:g}x): {acc['verdict']}")
    mg, mtol = res["measured_agreement"], res["measured_tolerance"]
    worst = {k: max(c[k] for per in mg.values() for c in per.values())
             for k in ("measure_relative", "steady_state_error_rad")}
    lines.append(f"lean C, every measure, against the engine over {len(mg)} runs: every measure "
                 f"{worst['measure_relative']:.1e} relative (tolerance "
                 f"{mtol['measure_relative']:g}), steady-state errors "
                 f"{worst['steady_state_error_rad']:.1e} rad (tolerance "
                 f"{mtol['steady_state_error_rad']:g}): "
                 + ("within" if res["measured_within_tolerance"] else "NOT within"))
    return "\n".join(lines)


def main(argv=None, prog=None) -> int:
    parser = argparse.ArgumentParser(prog=prog or "python -m bench.lean_c",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="1 s runs, 2 rounds (smoke run)")
    parser.add_argument("--out", type=results_path, default=DEFAULT_OUT,
                        help=f"results JSON, and .txt beside it (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    from bench.published import publish

    cache = Path(tempfile.mkdtemp(prefix="armctl-bench-lean-cache-"))
    try:
        start = time.perf_counter()
        res = run(*((1.0, 2) if args.quick else (10.0, 5)), cache=cache)
        res["wall_s"] = time.perf_counter() - start
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    return publish(args.out, res, format_report(res))


if __name__ == "__main__":
    raise SystemExit(main())

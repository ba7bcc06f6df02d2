"""``python -m bench.regroup``: where regrouping the plant pays, counted and timed.

The engine regroups a model's ``f(x, u, p)`` by default where
:func:`sim.engine.collect.regroup_pays` says so: where a step regrouped evaluates at most
:data:`~sim.engine.collect.REGROUP_GROWTH` times the operations it evaluates as derived (each
counted once the part that depends on the parameters alone is hoisted,
:func:`sim.engine.backends.codegen.varying_operations`). This measures the rule against the
time it is meant to predict: for each model, both counts, the rule's verdict, and ISMC's
closed loop on every case of :func:`sim.core.scenarios.cases_for` built both ways
(``regroup=False`` and ``True``), timed in interleaved rounds (thread CPU time, best round,
per RK4 step, dt = 1e-4 s): the default's time against the faster form's, and the largest
difference of the state ``x = [q, dq]`` between the two forms (rounding); and how long the
verdict took, the first time the process asked for it.

The models: the committed planar arms ``arm2`` and ``arm3``, and URDF chains derived by
``python -m derive --urdf`` into a temporary folder: the paper's arm from
``models/paper_arm2.urdf`` (a planar arm, but a chain's model), and UR5 and the Panda arm
from example-robot-data (``--arms`` picks some).
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.published import results_path

__all__ = ["run", "format_report", "main", "MODELS"]

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "regroup_results.json"
#: Every model this measures (the default) or can be asked for.
MODELS = ("arm2", "arm3", "paper_arm2_urdf", "ur5", "panda")


def _log(message: str) -> None:
    print(f"[bench.regroup] {message}", file=sys.stderr, flush=True)


def _load(name: str, work: Path):
    """The model ``name`` of :data:`MODELS`: a committed one as it is, a URDF one derived
    into ``work`` with its friction set to 0 (as :mod:`bench.arm_loops` runs it)."""
    from bench.pinocchio_reference import frictionless
    from sim.core.model import load_model

    if name in ("arm2", "arm3"):
        return load_model(name)
    if name == "paper_arm2_urdf":
        urdf, tip, target = HERE.parent / "models" / "paper_arm2.urdf", None, work / "paper_arm2"
    else:
        from bench.targets.large_arms import _arms

        folder, arms = _arms()
        urdf, tip = folder / arms[name][0], arms[name][1]
        target = work / name
    cmd = [sys.executable, "-m", "derive", "--urdf", str(urdf), "--out", str(target)]
    subprocess.run(cmd + (["--tip", tip] if tip else []), check=True, capture_output=True,
                   text=True)
    return frictionless(load_model(target.name, root=target.parent))


def run(models=MODELS, duration: float = 1.0, rounds: int = 5,
        dt: float = 1e-4) -> dict:
    """Everything in the module docstring; returns the results (JSON-ready)."""
    import numpy as np

    from bench.timing import interleaved
    from sim.core.scenarios import cases_for
    from sim.engine.backends.codegen import varying_operations
    from sim.engine.collect import REGROUP_GROWTH, collected
    from sim.engine.graph import default_regroup
    from sim.engine.layout import reference_input
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator
    from sim.studies.common.runs import design_controller

    load_before = os.getloadavg()
    work = Path(tempfile.mkdtemp(prefix="armctl-bench-regroup-"))
    settings = SimulationSettings(dt=dt, duration=duration)
    rows, tasks, runs = {}, {}, {}
    try:
        for name in models:
            _log(f"{name}: loading, counting and building both loops")
            model = _load(name, work)
            f = model.functions["f"]
            start = time.perf_counter()   # the verdict, first asked in this process
            pays = bool(default_regroup(model))
            decide_s = time.perf_counter() - start
            fixed = [f.index_in("p")]
            derived, regrouped = (varying_operations(g, fixed)
                                  for g in (f, collected(f, ("p",))))
            ctl = design_controller("ismc", model)
            cases = list(cases_for(model).values())
            sims = {form: Simulator(model, ctl, settings, cache=work / "cache",
                                    regroup=form == "regrouped")
                    for form in ("as derived", "regrouped")}
            inputs = [sims["as derived"].prepare(c.x0, reference_input(c)) for c in cases]
            dq = max(float(np.max(np.abs(sims["as derived"].run(i).x
                                         - sims["regrouped"].run(i).x))) for i in inputs)
            rows[name] = {"joints": model.n, "operations_as_derived": derived,
                          "operations_regrouped": regrouped, "growth": regrouped / derived,
                          "regroup_pays": pays, "decision_s": decide_s,
                          "cases": [c.name for c in cases], "max_abs_x_difference": dq}
            runs[name] = len(cases)
            for form, sim in sims.items():
                tasks[f"{name}: {form}"] = (lambda s, ii: lambda: [
                    s.run(i, record=False) for i in ii])(sim, inputs)
        _log(f"{len(tasks)} loops x {rounds} rounds")
        timed = interleaved(tasks, rounds)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for name, row in rows.items():
        ns = {form: timed[f"{name}: {form}"]["cpu"].best / (runs[name] * settings.steps) * 1e9
              for form in ("as derived", "regrouped")}
        row["ns_per_step"] = ns
        row["time_ratio"] = ns["regrouped"] / ns["as derived"]
        row["default_vs_faster"] = (ns["regrouped" if row["regroup_pays"] else "as derived"]
                                    / min(ns.values()))
    return {"models": rows, "growth_bound": REGROUP_GROWTH, "law": "ismc",
            "duration_s": duration, "dt": dt, "steps_per_run": settings.steps,
            "rounds": rounds, "clock": "thread CPU time, best round",
            "load_average": {"before": list(load_before), "after": list(os.getloadavg())},
            "cpu_count": os.cpu_count()}


def format_report(res: dict) -> str:
    lines = [f"Regrouping the plant: the rule (regroup where a step evaluates at most "
             f"{res['growth_bound']:g}x the operations as derived) against the time, "
             f"{res['law']} on every case, {res['duration_s']:g} s at dt = {res['dt']:g} s, "
             f"best of {res['rounds']} interleaved rounds (thread CPU, ns per RK4 step); load "
             f"average {res['load_average']['before'][0]:.2f} before, "
             f"{res['load_average']['after'][0]:.2f} after",
             "model              joints  operations  regrouped  growth  default     as derived  "
             "regrouped  regrouped/derived  default/faster  max |dx|  decided in",
             "-----------------  ------  ----------  ---------  ------  ----------  ----------  "
             "---------  -----------------  --------------  --------  ----------"]
    for name, r in res["models"].items():
        ns = r["ns_per_step"]
        lines.append(f"{name:<17}  {r['joints']:>6}  {r['operations_as_derived']:>10}  "
                     f"{r['operations_regrouped']:>9}  {r['growth']:>5.2f}x  "
                     f"{'regrouped' if r['regroup_pays'] else 'as derived':<10}  "
                     f"{ns['as derived']:>10.0f}  {ns['regrouped']:>9.0f}  "
                     f"{r['time_ratio']:>16.2f}x  {r['default_vs_faster']:>13.2f}x  "
                     f"{r['max_abs_x_difference']:>8.1e}  {r['decision_s']:>8.3f} s")
    lines.append("operations: per step of f once its parameter-only part is hoisted; max |dx|: "
                 "the largest difference of [q, dq] (rad, rad/s) between the two forms; decided "
                 "in: the default's verdict, wall, the first time this process asks for it")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.regroup",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--arms", nargs="+", choices=MODELS, default=list(MODELS),
                        metavar="MODEL", help="models to measure, from "
                        + ", ".join(MODELS) + " (default all)")
    parser.add_argument("--duration", type=float, default=1.0,
                        help="seconds per run (default 1)")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    parser.add_argument("--out", type=results_path, default=DEFAULT_OUT,
                        help=f"results JSON, and .txt beside it (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    if not (0 < args.duration <= 60):
        parser.error(f"argument --duration: {args.duration:g} is not in (0, 60]")
    if not 1 <= args.rounds <= 100:
        parser.error(f"argument --rounds: {args.rounds} is not in 1..100")
    from bench.published import publish

    start = time.perf_counter()
    res = run(tuple(dict.fromkeys(args.arms)), args.duration, args.rounds)
    res["wall_s"] = time.perf_counter() - start
    return publish(args.out, res, format_report(res))


if __name__ == "__main__":
    raise SystemExit(main())

"""``python -m bench.placement``: how much where a compiled loop lands in memory moves its time.

The same compiled library (the same bytes) of one arm's scalar loop (ISMC on its Case I,
1 s at dt = 1e-4 s, friction set to 0 as in :mod:`bench.arm_loops`), copied ``--copies``
times and each copy loaded in turn into this one process (:class:`bench.arm_loops.FreshLibrary`:
a new file, so new pages, at a new address), then timed: one untimed run, and the best of
``--rounds`` runs in thread CPU time, per RK4 step. Every copy computes the same bits; only
its placement differs (docs/baselines.md: at one hour of a morning such copies spread by
20 %, at another by 1-3 %). :mod:`bench.arm_loops` loads armctl's library afresh in every
round, as each of its references is a new process in every round.
"""
from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from bench.published import results_path

__all__ = ["run", "format_report", "main"]

DEFAULT_OUT = Path(__file__).resolve().parent / "placement_results.json"


def run(arm: str = "panda", copies: int = 12, rounds: int = 5, duration: float = 1.0,
        dt: float = 1e-4) -> dict:
    """Everything in the module docstring; returns the results (JSON-ready)."""
    import os

    import numpy as np

    from bench.arm_loops import FreshLibrary
    from bench.pinocchio_reference import frictionless
    from bench.targets.large_arms import derive_urdf_arms
    from sim.core.model import load_model
    from sim.core.scenarios import paper_cases
    from sim.engine.layout import reference_input
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator
    from sim.studies.common.runs import design_controller

    load_before = os.getloadavg()
    work = Path(tempfile.mkdtemp(prefix="armctl-bench-placement-"))
    try:
        folder = derive_urdf_arms(work)[arm]
        model = frictionless(load_model(folder.name, root=folder.parent))
        settings = SimulationSettings(dt=dt, duration=duration)
        case = paper_cases(model.n)["I"]
        sim = Simulator(model, design_controller("ismc", model), settings, cache=work / "cache")
        inputs = sim.prepare(case.x0, reference_input(case))
        reference = sim.run(inputs).x
        fresh = FreshLibrary(sim, work)
        ns, same = [], True
        for _ in range(copies):
            best = min(fresh.timed_run(inputs, settings.steps) for _ in range(rounds))
            ns.append(best)
            same = same and bool(np.array_equal(sim.run(inputs).x, reference))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {"arm": arm, "law": "ismc", "copies": copies, "rounds": rounds,
            "duration_s": duration, "dt": dt, "ns_per_step": ns, "same_bits": same,
            "clock": "thread CPU time, best of the rounds per copy",
            "load_average": {"before": list(load_before), "after": list(os.getloadavg())}}


def format_report(res: dict) -> str:
    ns = res["ns_per_step"]
    return "\n".join([
        f"{res['arm']} {res['law']}, Case I, {res['duration_s']:g} s at dt = {res['dt']:g} s: "
        f"the same compiled library in {res['copies']} copies loaded into one process, best of "
        f"{res['rounds']} runs each (thread CPU, ns per RK4 step); load average "
        f"{res['load_average']['before'][0]:.2f} before, {res['load_average']['after'][0]:.2f} "
        "after",
        "  " + ", ".join(f"{v:.0f}" for v in ns),
        f"  fastest {min(ns):.0f}, slowest {max(ns):.0f} ({max(ns) / min(ns) - 1:.0%} more); "
        f"every copy the same bits: {'yes' if res['same_bits'] else 'NO'}"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.placement",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--arm", choices=("ur5", "panda"), default="panda",
                        help="the URDF arm (default panda)")
    parser.add_argument("--copies", type=int, default=12, help="library copies (default 12)")
    parser.add_argument("--rounds", type=int, default=5, help="timed runs per copy (default 5)")
    parser.add_argument("--out", type=results_path, default=DEFAULT_OUT,
                        help=f"results JSON, and .txt beside it (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    for flag, value in (("--copies", args.copies), ("--rounds", args.rounds)):
        if not 1 <= value <= 1000:
            parser.error(f"argument {flag}: {value} is not in 1..1000")
    from bench.published import publish

    start = time.perf_counter()
    res = run(args.arm, args.copies, args.rounds)
    res["wall_s"] = time.perf_counter() - start
    return publish(args.out, res, format_report(res))


if __name__ == "__main__":
    raise SystemExit(main())

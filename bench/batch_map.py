"""``python -m bench.batch_map``: batch runs through threads over FunctionBuffers (what
``Simulator.simulate_batch`` does) against CasADi's own ``map(K, "thread", 2)`` of the same
compiled horizon, in one process. Prints ms per 10 s ISMC run of Case I for each."""
from __future__ import annotations

import argparse
import time

import numpy as np


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.batch_map", description=__doc__)
    parser.add_argument("--runs", type=int, default=20, help="runs per batch (default 20)")
    args = parser.parse_args(argv)
    from sim.engine.settings import SimulationSettings
    from sim.model import load_model
    from sim.scenarios import paper_cases
    from sim.engine.simulator import Simulator
    from sim.study.runner import design_controller
    from sim.study.variants import resolve_variant

    model = load_model()
    sim = Simulator(model, design_controller("ismc", model, resolve_variant("paper")), SimulationSettings())
    case, K = paper_cases()["I"], args.runs
    start = time.perf_counter()
    sim.simulate_batch(np.tile(case.x0, (K, 1)), case.reference_vector(), reduce=lambda k, tr: None)
    threads = (time.perf_counter() - start) / K
    mapped = sim.function.map(K, "thread", 2)
    columns = [np.tile(v[:, None], (1, K)) for v in (case.x0, model.p, case.reference_vector(), np.zeros(8))]
    start = time.perf_counter()
    mapped(*columns, np.zeros((0, K)))
    casadi_map = (time.perf_counter() - start) / K
    print(f"{K} runs of 10 s: threads over FunctionBuffers {threads * 1e3:.1f} ms/run, "
          f"CasADi map('thread', 2) {casadi_map * 1e3:.1f} ms/run ({casadi_map / threads:.1f}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

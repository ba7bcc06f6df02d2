"""The engine's compiled loop against the best hand-written scalar C (issue 14, target 2),
and what the study's measures cost inside it (target 1).

The engine here runs the model as derived (``regroup=False``), the loop the C is written to
reproduce bit for bit; the default loop, regrouped on this arm, is held against the lean C
in :mod:`bench.lean_c` (issue 26).

The workload is the issue's: ISMC on the paper's three cases, ``record=False`` (the measures
accumulate in the loop, no trajectory is kept), dt = 0.1 ms. The C is ``bench/c/closed_loop.c``
built with each flag set of :data:`~bench.baselines.c_loop.FLAG_SETS` and with and without
the measures; the engine is a :class:`~sim.engine.simulator.Simulator` as the study builds
it, and the same loop built with the measures left out (:func:`engine_without_measures`).
A first pass runs them all in interleaved rounds (thread CPU time, best round each) to pick
the fastest flags. With those, the comparisons that decide the targets are then timed in
back-to-back pairs (one run each, the cases in turn; which side goes first alternates), each
pair's difference and ratio kept, and reported as medians with quartiles: the engine against
the C (target 2), both keeping their trajectories, each with and without the measures
(target 1), every group of measures alone in the C, and the C with the (zero) disturbance
terms the engine's step evaluates. A burst of load from another session then spoils a pair,
not a side. Last, the C reproduces the engine's nine runs bit for bit: trajectory, torques
and every measure.
"""
from __future__ import annotations

from contextlib import contextmanager

from bench.agreement import compare_runs
from bench.baselines.c_loop import (
    FLAG_SETS,
    MEASURE_GROUPS,
    STUDY,
    CLoop,
    Features,
    gain_vector,
)
from bench.study import Study
from bench.timing import interleaved, paired

__all__ = ["engine_without_measures", "kernel_benchmark", "NO_MEASURES"]

#: The C without the measures (and without the divergence test that rides on them).
NO_MEASURES = Features(disturbance=False, noise=False, measures=())


@contextmanager
def _measures_left_out():
    """Build steps whose measures pass through unchanged (so does the divergence flag)."""
    import sim.engine.graph as graph

    saved = graph.update_sample, graph.update_torque
    graph.update_sample = lambda acc, *args, **kwargs: acc
    graph.update_torque = lambda acc, *args, **kwargs: acc
    try:
        yield
    finally:
        graph.update_sample, graph.update_torque = saved


def engine_without_measures(model, controller, settings, cache=None,
                            regroup: bool | None = None):
    """The study's compiled loop with the measures (and the divergence test) left out:
    the difference to the real one is what the measures cost per sample. Its runs report
    a completed status and no measures. ``regroup`` as for the
    :class:`~sim.engine.simulator.Simulator`."""
    from sim.core.metrics import RunMetrics
    from sim.core.trajectory import RunStatus
    from sim.engine.simulator import Simulator

    class Unmeasured(Simulator):
        def metrics_of(self, z, inputs, steps):
            return RunMetrics(RunStatus())

    with _measures_left_out():
        return Unmeasured(model, controller, settings, cache=cache, regroup=regroup)


def _per_step(seconds: float, runs: int, steps: int) -> float:
    return seconds / (runs * steps) * 1e9


def kernel_benchmark(study: Study, settings, rounds: int, cache=None,
                     controller: str = "ismc", pairs: int = 10) -> dict:
    """Engine against C for ``controller`` on every case of ``study``; see the module docstring."""
    from sim.engine.simulator import Simulator

    model, ctl = study.model, study.controllers[controller]
    law = study.laws[controller]
    runs = [r for r in study.runs if r.controller == controller]
    # the loop as derived, which the C reproduces (bench.lean_c times the default one)
    sim = Simulator(model, ctl, settings, cache=cache, regroup=False)
    bare = engine_without_measures(model, ctl, settings, cache=cache, regroup=False)
    inputs = [sim.prepare(r.x0, r.r) for r in runs]
    gains = gain_vector(law)
    builds = {}
    try:
        for label, flags in FLAG_SETS.items():
            builds[label] = CLoop(flags, STUDY)
            builds[label + ", no measures"] = CLoop(flags, NO_MEASURES)

        def c_task(loop):
            return lambda: [loop.run_like(law, sim, i, gains=gains) for i in inputs]

        engine = lambda: [sim.run(i, record=False) for i in inputs]  # noqa: E731
        tasks = {"engine": engine,
                 "engine, no measures": lambda: [bare.run(i, record=False) for i in inputs]}
        tasks.update({f"C {label}": c_task(loop) for label, loop in builds.items()})
        N, K = settings.steps, len(runs)
        first = interleaved(tasks, rounds)
        ns1 = {name: _per_step(t["cpu"].best, K, N) for name, t in first.items()}
        best = min(FLAG_SETS, key=lambda label: ns1[f"C {label}"])
        ref = f"C {best}"
        best_loop = builds[best]

        for group in MEASURE_GROUPS:
            builds[f"{best}, only {group}"] = CLoop(FLAG_SETS[best], Features(False, False, (group,)))
        # the engine's generality: its step evaluates the (here zero) disturbance every stage
        builds[f"{best}, disturbance"] = CLoop(FLAG_SETS[best], Features(True, False))

        def c_run(loop, record=False):   # pair i runs case i mod 3
            return lambda i: loop.run_like(law, sim, inputs[i % K], gains=gains, record=record)

        def engine_run(simulator, record=False):
            return lambda i: simulator.run(inputs[i % K], record=record)

        none = c_run(builds[f"{best}, no measures"])
        half = max(2, pairs // 2)
        pairs_of = {
            "engine / C": paired(engine_run(sim), c_run(best_loop), pairs),
            "engine, trajectory kept / C, trajectory kept": paired(
                engine_run(sim, True), c_run(best_loop, True), half),
            "engine measures": paired(engine_run(sim), engine_run(bare), pairs),
            "C measures": paired(c_run(best_loop), none, pairs),
            **{f"C {g}": paired(c_run(builds[f"{best}, only {g}"]), none, half)
               for g in MEASURE_GROUPS},
            "C disturbance terms": paired(c_run(builds[f"{best}, disturbance"]), c_run(best_loop),
                                          half)}
        per_sample = {name: {k: v / N * 1e9 for k, v in p["difference"].items()}
                      for name, p in pairs_of.items()}
        ratios = {name: p["ratio"] for name, p in pairs_of.items()}
        agreement = nine_run_agreement(study, settings, best_loop, cache)
        return {
            "controller": controller, "cases": [r.case for r in runs], "steps_per_run": N,
            "rounds": rounds, "pairs": pairs, "reference": ref, "best_flags": best,
            "passes": {"flags": ns1},
            "times": {name: t["cpu"].as_dict() for name, t in first.items()},
            "paired": {name: {k: p[k] for k in ("pairs", "differences", "ratios")}
                       for name, p in pairs_of.items()},
            "paired_ns_per_step": per_sample, "paired_ratios": ratios,
            "c_commands": {label: loop.command for label, loop in builds.items()},
            "flag_study": {label: ns1[f"C {label}"] for label in FLAG_SETS},
            "kernel_vs_best_c": ratios["engine / C"]["median"],
            "kernel_vs_best_c_quartiles": [ratios["engine / C"]["q1"], ratios["engine / C"]["q3"]],
            "kernel_vs_best_c_best_rounds": ns1["engine"] / ns1[ref],
            "kept_vs_c_kept": ratios["engine, trajectory kept / C, trajectory kept"]["median"],
            "disturbance_terms_ns_per_step": per_sample["C disturbance terms"]["median"],
            "measures_ns_per_sample": {"engine": per_sample["engine measures"]["median"],
                                       "C": per_sample["C measures"]["median"],
                                       "paired": {"engine": per_sample["engine measures"],
                                                  "C": per_sample["C measures"]},
                                       "pairs": pairs,
                                       "difference of best rounds": {
                                           "engine": ns1["engine"] - ns1["engine, no measures"],
                                           "C": ns1[ref] - ns1[f"{ref}, no measures"]},
                                       "C by group": {g: per_sample[f"C {g}"]["median"]
                                                      for g in MEASURE_GROUPS}},
            "instructions": {"step": sim.step.n_instructions(),
                             "step without measures": bare.step.n_instructions()},
            "agreement": agreement,
        }
    finally:
        for loop in builds.values():
            loop.close()


def nine_run_agreement(study: Study, settings, loop: CLoop, cache=None) -> dict:
    """Every run of the study in the engine and in C (trajectories kept), compared."""
    from sim.engine.simulator import Simulator

    out = {}
    for name, ctl in study.controllers.items():
        sim = Simulator(study.model, ctl, settings, cache=cache, regroup=False)
        for run in (r for r in study.runs if r.controller == name):
            inputs = sim.prepare(run.x0, run.r)
            out[run.label] = compare_runs(sim.run(inputs),
                                          loop.run_like(study.laws[name], sim, inputs, record=True))
    return {"runs": out, "bitwise": sum(v["bitwise"] for v in out.values()), "total": len(out)}

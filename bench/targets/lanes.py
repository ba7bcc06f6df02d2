"""Batches against scalar C (issue 14, target 3): the robustness workload per core.

The workload is ``python -m sim.robustness``'s: every controller on every case, each sample
with its perturbed plant (masses, lengths, a tip payload), its step and sine torque
disturbances and its noise stream (measurement noise on q and dq, band-limited torque
noise), the measures accumulated in the loop. The engine runs it as the study does
(:func:`sim.studies.robustness.run.evaluate_chunk` on one thread: W samples in the SIMD lanes
of each controller's and case's group, in lockstep, each sample's noise drawn once per chunk
and shared by its runs), with ``lanes="fast"`` (libmvec), ``"exact"`` (libm per lane) and
``"off"`` (the scalar engine, one run at a time). The C runs the same runs one at a time with
the same plants, disturbances and noise rows; its noise is drawn before the clock starts
(the engine's is timed), which favours the C. Throughput is RK4 steps of one run per second
of one core (thread CPU time); best of interleaved rounds.
"""
from __future__ import annotations

from bench.agreement import compare_measures, measures_of
from bench.baselines.c_loop import ROBUSTNESS, CLoop, gain_vector, loops_as_derived
from bench.baselines.laws import law_from_controller
from bench.study import CONTROLLERS
from bench.timing import interleaved
from sim.engine.layout import reference_input

__all__ = ["lanes_benchmark", "MODES"]

MODES = ("fast", "exact", "off")


def _engine_measures(chunk: dict, controllers, cases) -> dict:
    return {(ctl, case): chunk[ctl][case] for ctl in controllers for case in cases}


def lanes_benchmark(duration: float, samples: int | None, rounds: int, flags=("-O3",),
                    dt: float = 1e-4, seed: int = 0, modes=MODES) -> dict:
    """Throughput of the engine's batch modes and of the scalar C on the robustness workload.

    ``samples`` defaults to one lane group (W samples); ``flags`` are the scalar C's (the
    kernel benchmark's fastest). The study's loops run the model as derived, as the C does
    (:func:`~bench.baselines.c_loop.loops_as_derived`), so that the exact lanes can equal it
    bit for bit; the study keeps its simulators, so they are built afresh on both sides.
    """
    from sim.studies.robustness import run as robustness

    robustness._simulator.cache_clear()
    try:
        with loops_as_derived():
            return _lanes_benchmark(duration, samples, rounds, flags, dt, seed, modes)
    finally:
        robustness._simulator.cache_clear()


def _lanes_benchmark(duration, samples, rounds, flags, dt, seed, modes) -> dict:
    from dataclasses import replace

    from sim.core.model import load_model
    from sim.core.scenarios import CASE_NAMES, paper_cases
    from sim.engine.backends.lanes import native_width
    from sim.engine.simulator import Simulator
    from sim.studies.common.perturbations import noise_record
    from sim.studies.common.runs import design_controller
    from sim.studies.robustness.run import evaluate_chunk
    from sim.studies.robustness.samples import sample_of
    from sim.studies.robustness.spec import RobustnessSpec

    width = native_width()
    count = width if samples is None else samples
    base = RobustnessSpec(dt=dt, duration=duration, samples=count, seed=seed)
    specs = {mode: replace(base, lanes=mode) for mode in modes}
    controllers, cases = list(CONTROLLERS), list(CASE_NAMES)   # the laws the C has
    indices = list(range(count))
    for spec in specs.values():                   # build, compile or load: not timed
        evaluate_chunk(spec, cases, controllers, indices[:1], threads=1)

    model = load_model(base.model)
    scenarios = paper_cases(model.n)
    st = base.settings
    draws = [sample_of(base, i) for i in indices]
    noise = [noise_record(base.perturbation, draws[i].noise_seed, st.steps, model.n, st.dt)
             for i in indices]
    c_runs = []
    for ctl in controllers:
        ctl_object = design_controller(ctl, model)
        sim = Simulator(model, ctl_object, st, exogenous=True, disturbance=True)
        law = law_from_controller(ctl_object, model)
        for case in cases:
            sc = scenarios[case]
            for i in indices:
                inputs = sim.prepare(sc.x0, reference_input(sc), p=draws[i].p, d=draws[i].d)
                c_runs.append((ctl, case, i, law, sim, inputs, noise[i], gain_vector(law)))
    loop = CLoop(flags, ROBUSTNESS)
    try:
        def c_batch():
            return [loop.run_like(law, sim, inputs, w=w, gains=g)
                    for _, _, _, law, sim, inputs, w, g in c_runs]

        tasks = {f"engine lanes={mode}": (lambda spec=spec: evaluate_chunk(
                     spec, cases, controllers, indices, threads=1)) for mode, spec in specs.items()}
        tasks["C"] = c_batch
        timed = interleaved(tasks, rounds)
    finally:
        loop.close()

    run_steps = len(c_runs) * st.steps
    c_results = timed["C"]["last"]
    c_measures = {}
    for (ctl, case, i, *_), result in zip(c_runs, c_results):
        c_measures.setdefault((ctl, case), [None] * count)[i] = measures_of(result.metrics)
    agreement = {}
    for mode in modes:
        engine = _engine_measures(timed[f"engine lanes={mode}"]["last"], controllers, cases)
        pairs = [(_comparable(e), c) for key in engine for e, c in zip(engine[key], c_measures[key])]
        agreement[f"engine lanes={mode} vs C"] = compare_measures(pairs)
    if "fast" in modes and "exact" in modes:
        fast = _engine_measures(timed["engine lanes=fast"]["last"], controllers, cases)
        exact = _engine_measures(timed["engine lanes=exact"]["last"], controllers, cases)
        agreement["fast vs exact"] = compare_measures(
            (_comparable(a), _comparable(b)) for key in fast for a, b in zip(fast[key], exact[key]))
    per_core = {name: run_steps / t["cpu"].best for name, t in timed.items()}
    return {
        "width": width, "samples": count, "controllers": controllers, "cases": cases,
        "duration_s": duration, "dt": dt, "runs": len(c_runs), "run_steps": run_steps,
        "c_command": loop.command, "c_steps_taken": sum(r.steps for r in c_results),
        "rounds": rounds,
        "times": {name: {k: t[k].as_dict() for k in ("cpu", "wall")} for name, t in timed.items()},
        "steps_per_core_second": per_core,
        "ns_per_run_step": {name: 1e9 / v for name, v in per_core.items()},
        "vs_c": {name: v / per_core["C"] for name, v in per_core.items()},
        "agreement": agreement,
    }


def _comparable(summary: dict) -> dict:
    """A robustness summary in the shape of :func:`~bench.agreement.measures_of`."""
    if summary["diverged"]:
        return {"diverged_at": summary["diverged_at"]}
    return {k: v for k, v in summary.items() if k != "diverged"}

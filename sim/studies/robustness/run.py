"""Monte Carlo robustness and chattering of the controllers (``python -m sim.robustness``).

Controllers are designed on the nominal model. They then run against perturbed plants,
torque disturbances and measurement noise, drawn by :mod:`sim.studies.common.perturbations` (seeded,
with the same draws for every controller and case). For each case and controller the
study reports MSE, ECI, the maximum error after settling (``max |e|`` over the second
half of the run) and chattering (total variation of u per second, sign changes and
reversals of u per second). It gives the median and the 5-95 % range, box plots, a
boundary-layer sweep (:mod:`sim.studies.common.boundary_layer`) and ``robustness.json`` with every
sample's inputs and outputs. A sample that diverges is recorded as diverged, with its
inputs, and counted.

Work is split into chunks of samples. Locally each chunk runs on threads; with
``--scheduler tcp://HOST:PORT`` the chunks are Dask tasks (the task is
:func:`evaluate_chunk` of this module, which a worker imports: nothing is sent from
``__main__``). A chunk's numbers depend only on its sample indices (each sample is drawn
from its index), so both ways give identical results, and no part of the study holds
more than a few chunks: :func:`iter_robustness` yields them as they complete, and
``python -m sim.robustness`` writes them to disk at once
(:mod:`sim.studies.robustness.records`).
"""
from __future__ import annotations

import dataclasses
import itertools
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from pathlib import Path

import numpy as np

from sim.engine.batch import lockstep
from sim.engine.layout import reference_input
from sim.engine.simulator import Simulator
from sim.studies.common.cases import needs_stream, study_cases
from sim.studies.common.perturbations import NoiseStream
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller, loop_timing
from sim.studies.robustness.records import FIELDS, SampleRecords
from sim.studies.robustness.result import RobustnessResult
from sim.studies.robustness.samples import cached_model, sample_of
from sim.studies.robustness.spec import RobustnessSpec

__all__ = ["SchedulerError", "connect", "evaluate_chunk", "chunks_of", "iter_robustness",
           "run_robustness", "quantity", "summary_row", "summarise_runs", "summarise_records"]


class SchedulerError(ValueError):
    """The Dask scheduler cannot be reached (or Dask is not installed)."""


def connect(address: str, timeout: float = 10.0):
    """A ``distributed.Client`` of the scheduler at ``address``, or :class:`SchedulerError`
    after ``timeout`` seconds (before any work is sent)."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise SchedulerError("needs Dask: pip install 'armctl[dask]'") from None
    try:
        return Client(address, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as err:
        raise SchedulerError(f"cannot reach the Dask scheduler at {address} "
                             f"({str(err).strip().splitlines()[0][:160]})") from None


@lru_cache(maxsize=16)
def _scenarios(spec: RobustnessSpec) -> dict:
    """The study's cases by name (the default ones, or its scenario file's)."""
    return study_cases(cached_model(spec.model), resolve_reading(spec.reading).sine_start,
                       spec.scenario_file, spec.duration)


@lru_cache(maxsize=16)
def _simulator(spec: RobustnessSpec, controller: str) -> Simulator:
    model = cached_model(spec.model)
    ctl = design_controller(controller, model, resolve_reading(spec.reading),
                            loop_timing(spec.settings, spec.hardware), spec.feedforward)
    scenarios = _scenarios(spec)
    return Simulator(model, ctl, spec.settings, exogenous=True, disturbance=True,
                     hardware=spec.hardware,
                     reference_stream=needs_stream(scenarios[c] for c in spec.cases))


def _summary(m) -> dict:
    """One sample's record in robustness.json from its run's measures (:data:`FIELDS`)."""
    if not m.completed:
        return {"diverged": True, "diverged_at": m.status.diverged_at}
    values = {"mse": m.mse, "eci": m.eci, "max_error": m.max_error, **m.chattering}
    return {"diverged": False, **{name: values[name].tolist() for name in FIELDS}}


def evaluate_chunk(spec: RobustnessSpec, cases, controllers, indices,
                   threads: int = 1) -> dict:
    """``{controller: {case: [summary per index]}}`` for the given sample indices.

    The samples run W at a time in the SIMD lanes of :mod:`sim.engine.batch` (lane ``l`` of
    every controller's and case's group is the same sample), in lockstep chunk by chunk, so
    that each sample's noise is drawn once per chunk and shared by its runs of every
    controller and case: the paired design, and most of the sampling cost saved. Blocks of
    samples spread over ``threads``; every number depends only on its sample, which is
    drawn here from its index (so a worker needs nothing but ``spec`` and the indices).
    """
    model = cached_model(spec.model)
    scenarios = _scenarios(spec)
    sims = {ctl: _simulator(spec, ctl) for ctl in controllers}
    streamed = needs_stream(scenarios[c] for c in spec.cases)
    backends = {ctl: None if spec.lanes == "off" else sim.lanes(spec.lanes)
                for ctl, sim in sims.items()}
    dt, n = spec.settings.dt, model.n
    indices = list(indices)

    def inputs(sim, case, sample):
        sc = scenarios[case]
        return sim.prepare(sc.x0, sc if streamed else reference_input(sc), p=sample.p,
                           d=sample.d)

    def stream(sample):
        return NoiseStream(spec.perturbation, sample.noise_seed, n, dt)

    def block(members: list[int]) -> dict:
        chosen = [sample_of(spec, i) for i in members]
        if any(b is None for b in backends.values()):  # no compiler: one run at a time
            return {(ctl, case): [_summary(sim.run(inputs(sim, case, s),
                                                   sim.stream(scenarios[case], stream(s)),
                                                   record=False).metrics) for s in chosen]
                    for ctl, sim in sims.items() for case in cases}
        streams = [stream(s) for s in chosen]
        keys = [(ctl, case) for ctl in controllers for case in cases]
        groups = [(sims[ctl], backends[ctl], [inputs(sims[ctl], case, s) for s in chosen])
                  for ctl, case in keys]
        if streamed:  # each sample's noise (drawn once per chunk), then its case's reference
            drawn = {}

            def rows(g, start, count):
                if drawn.get("start") != start:
                    drawn.update(start=start, noise=[st(start, count) for st in streams],
                                 references={})
                references = drawn["references"]
                case = keys[g][1]
                if case not in references:  # zero noise, the case's reference: once a chunk
                    references[case] = sims[keys[g][0]].stream(scenarios[case])(start, count)
                width = 3 * n
                return [np.hstack([w, references[case][:, width:]]) for w in drawn["noise"]]

            metrics = lockstep(groups, rows, per_group=True)
        else:
            metrics = lockstep(groups, lambda start, count: [st(start, count) for st in streams])
        return {key: [_summary(m) for m in ms] for key, ms in zip(keys, metrics)}

    width = next(iter(backends.values())).width if all(backends.values()) else 1
    blocks = [indices[i: i + width] for i in range(0, len(indices), width)]
    if threads > 1 and len(blocks) > 1:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            parts = list(pool.map(block, blocks))
    else:
        parts = [block(b) for b in blocks]
    return {ctl: {case: [s for part in parts for s in part[(ctl, case)]] for case in cases}
            for ctl in controllers}


def chunks_of(samples: int, size: int):
    """The chunks of sample indices, ``range(0, size)``, ``range(size, 2 size)``, ...
    (made one at a time: nothing here grows with ``samples``)."""
    return (range(i, min(i + size, samples)) for i in range(0, samples, size))


def iter_robustness(spec: RobustnessSpec, cases, controllers, *, scheduler=None,
                    chunk: int = 32, threads: int = 2):
    """Yield ``(indices, {controller: {case: [summary per index]}})`` for every chunk of
    samples, as each completes: in order locally; in any order on a Dask cluster, where
    ``scheduler`` (an address or a ``distributed.Client``) gets at most two chunks per
    worker thread at a time, so that neither side holds the whole study."""
    jobs = chunks_of(spec.samples, chunk)
    if scheduler is None:
        for idx in jobs:
            yield idx, evaluate_chunk(spec, cases, controllers, idx, threads)
        return
    from dask.distributed import as_completed

    owned = isinstance(scheduler, str)
    client = connect(scheduler) if owned else scheduler
    try:
        pending, done = {}, as_completed()

        def submit(idx) -> None:
            future = client.submit(evaluate_chunk, spec, list(cases), list(controllers),
                                   list(idx), 1, pure=False)
            pending[future] = idx
            done.add(future)

        for idx in itertools.islice(jobs, max(2, 2 * sum(client.nthreads().values()))):
            submit(idx)
        for future in done:
            idx = pending.pop(future)
            result = future.result()
            following = next(jobs, None)
            if following is not None:
                submit(following)
            yield idx, result
    finally:
        if owned:
            client.close()


def run_robustness(spec: RobustnessSpec, cases, controllers, *, scheduler=None,
                   chunk: int = 32, threads: int = 2, progress=None) -> dict:
    """``{controller: {case: [summary per sample]}}``, locally or on a Dask cluster, held in
    memory (:func:`iter_robustness` with :class:`~sim.studies.robustness.records.SampleRecords`
    keeps a study of any size on disk instead).

    ``progress(runs)``, if given, is called with the number of runs each finished chunk held.
    """
    out = {ctl: {case: [None] * spec.samples for case in cases} for ctl in controllers}
    for idx, result in iter_robustness(spec, cases, controllers, scheduler=scheduler,
                                       chunk=chunk, threads=threads):
        for ctl in controllers:
            for case in cases:
                for i, summary in zip(idx, result[ctl][case]):
                    out[ctl][case][i] = summary
        if progress is not None:
            progress(len(idx) * len(cases) * len(controllers))
    return out


#: The summarised quantities per (controller, case) beyond ``mse_link<i>``: the field they
#: come from and how its per-joint values combine.
_COMBINED = {"eci_total": ("eci", "sum"), "max_error": ("max_error", "max"),
             "tv_rate": ("tv_rate", "sum"), "sign_change_rate": ("sign_change_rate", "sum"),
             "reversal_rate": ("reversal_rate", "sum"), "mse_sum": ("mse", "sum")}


def quantity(field, key: str) -> np.ndarray:
    """Quantity ``key`` of the completed samples from ``field(name)`` (shape (completed, n)
    per field of :data:`FIELDS`): ``mse_link<i>`` per link, ECI and the chattering rates
    summed over links, ``max_error`` the largest, ``mse_sum`` the links' MSE summed."""
    if key.startswith("mse_link"):
        return field("mse")[:, int(key[len("mse_link"):]) - 1]
    name, how = _COMBINED[key]
    values = field(name)
    return values.sum(axis=1) if how == "sum" else values.max(axis=1)


def summary_row(controller: str, case: str, samples: int, completed: int, field, n: int) -> dict:
    """Median and 5-95 % range of each quantity (:func:`quantity`), one at a time."""
    row = {"controller": controller, "case": case, "samples": samples,
           "diverged": samples - completed}
    if completed:
        keys = [f"mse_link{i + 1}" for i in range(n)] + [k for k in _COMBINED if k != "mse_sum"]
        for key in keys:
            p5, med, p95 = np.percentile(quantity(field, key), [5, 50, 95])
            row[key] = {"median": float(med), "p5": float(p5), "p95": float(p95)}
    return row


def _dict_field(summaries: list):
    ok = [s for s in summaries if not s["diverged"]]
    return ok, lambda name: np.array([s[name] for s in ok], dtype=float)


def summarise_runs(runs: dict) -> list[dict]:
    """Median and 5-95 % range per (controller, case) of each metric (summed over links
    for ECI and the chattering rates, per link for MSE, max over links for max error)."""
    rows = []
    for ctl, per_case in runs.items():
        for case, summaries in per_case.items():
            ok, field = _dict_field(summaries)
            n = len(ok[0]["mse"]) if ok else 0
            rows.append(summary_row(ctl, case, len(summaries), len(ok), field, n))
    return rows


def summarise_records(records: SampleRecords, cases, controllers) -> list[dict]:
    """:func:`summarise_runs` of a study kept on disk, reading one quantity at a time."""
    rows = []
    for ctl in controllers:
        for case in cases:
            completed = int(records.completed(ctl, case).sum())
            rows.append(summary_row(ctl, case, records.samples, completed,
                                    records.field(ctl, case), records.n))
    return rows




#: Scratch folder (inside the output folder) of the per-sample records.
RECORDS_FOLDER = ".samples"


def run(spec: RobustnessSpec, out: Path, *, scheduler=None, where: str = "local threads",
        threads: int = 2, progress=None) -> RobustnessResult:
    """The whole study: every sample of every law and case, then the boundary-layer sweep.

    The per-sample records go to ``out / .samples`` as chunks complete (any number of
    samples in bounded memory); ``scheduler`` (a ``distributed.Client``, or None for local
    ``threads``) runs the chunks, ``where`` names it in the result; ``progress(runs)`` is told each chunk's run count. The
    result's :meth:`~RobustnessResult.close` removes the records once written.
    """
    import time

    from sim.controllers import names
    from sim.studies.common.boundary_layer import has_boundary_layer, phi_sweep

    if not spec.controllers:
        spec = dataclasses.replace(spec, controllers=tuple(names()))
    cases, controllers = list(spec.cases), list(spec.controllers)
    start = time.perf_counter()
    records = SampleRecords(Path(out) / RECORDS_FOLDER, controllers, cases, cached_model(spec.model).n,
                            spec.samples)
    try:
        for idx, result in iter_robustness(spec, cases, controllers, scheduler=scheduler,
                                           threads=threads):
            records.store(idx, result)
            if progress is not None:
                progress(len(idx) * len(cases) * len(controllers))
        elapsed = time.perf_counter() - start
        table = summarise_records(records, cases, controllers)
        sweep_controllers = [c for c in controllers if has_boundary_layer(c)]
        sweep = None
        if spec.phis and sweep_controllers:
            sweep = phi_sweep(cached_model(spec.model), resolve_reading(spec.reading), spec.settings,
                              cases, sweep_controllers, list(spec.phis), spec.hardware,
                              scenarios=_scenarios(spec))
    except BaseException:
        records.close()
        raise
    return RobustnessResult(spec=spec, records=records, table=table, phi_sweep=sweep,
                            scheduler=where, seconds=elapsed)

"""A systematic search of the paper's readings, each scored by its distance to the paper.

A reading combines

- a horizon ``T`` (s). One run of the longest horizon holds every shorter one as its
  prefix, and :func:`sim.core.metrics.measure_horizons` measures each prefix exactly as a
  run of that length;
- a gravity convention (:data:`GRAVITY`): Appendix I as printed (``q1`` from the
  horizontal), ``q1`` from the hanging or the upright vertical (their own generated
  models, ``<model>_hanging`` and ``<model>_upright``: G and the design point change),
  or ``g = 0`` (a plant parameter). Every controller is designed on, and its nominal
  terms evaluated with, the same model as the plant;
- any subset of the readings in :data:`SEARCH_VARIANTS` (ISMC's M-scaling and zero
  start, the sine links' start, OISMC's compensation, Appendix II's A).

For each controller only the readings that change it are combined: those that set its
settings or the sine start, and a linearisation under which its design has other gains
(:func:`relevant_variants`). Every law runs with runtime gains, so readings that only
change gains share one compiled loop; a reading that changes a law's structure is its
own compiled loop (cached). Identical runs (Case I has no sine link, so the sine start
leaves it alone) run once.

Each (controller, reading) is scored by :func:`sim.studies.paper.published.distance_to_paper`, the
median of ``|log10(ours / paper)|`` at the resolution floors. The claims are judged under
every full reading too (:func:`sim.studies.paper.claims.claim_verdicts`), to show what holds
whatever the reading.
"""
from __future__ import annotations

import itertools
import math
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from sim.core.metrics import measure_horizons
from sim.core.model import load_model
from sim.core.scenarios import CASE_NAMES, paper_cases
from sim.engine.backends.cache import find_compiler
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import EngineMode, Simulator
from sim.studies.common.gravity_floor import gravity_reference_eci_at
from sim.studies.common.readings import READINGS, resolve_reading
from sim.studies.common.runs import controller_settings, design_controller
from sim.studies.paper.claims import claim_verdicts
from sim.studies.paper.criteria import VERDICTS
from sim.studies.paper.published import (
    distance_to_paper,
    paper_tables,
    paper_values,
    reproduced_values,
    resolved,
)
from sim.studies.readings.result import ReadingsResult
from sim.studies.readings.spec import GRAVITY, Gravity, SearchSettings

__all__ = ["run", "load_convention", "relevant_readings", "search_readings", "WORKERS", "held_bytes"]

#: Runs measured at once (threads); each holds its whole trajectory while it is measured.
WORKERS = 2


def held_bytes(settings: SearchSettings, n: int) -> int:
    """Memory the search holds at most: :data:`WORKERS` runs of the longest horizon, each
    its trajectory (``t``, ``x``, ``u`` and at most ``3 n`` law states: ``8 (1 + 6 n)``
    bytes a sample) and the temporaries of :func:`sim.core.metrics.measure_horizons` (1.8 times
    the trajectory, measured with ``tracemalloc`` on an 80 s ISMC run of arm2)."""
    samples = round(settings.longest / settings.dt) + 1
    return int(WORKERS * 2.8 * 8 * (1 + 6 * n) * samples)


def load_convention(base: str, gravity: Gravity):
    """The generated model of ``base`` under ``gravity`` (raises what :func:`load_model`
    raises when ``<base><suffix>`` is not generated)."""
    model = load_model(base + gravity.model_suffix)
    if gravity.zero:
        model = model.with_parameters({name: 0.0 for name, kind in
                                       zip(model.parameter_names, model.parameter_kinds)
                                       if kind == "gravity"})
    return model


def relevant_readings(controller: str, model, readings) -> tuple[str, ...]:
    """The readings among ``readings`` that change ``controller`` on ``model``: those that
    set its settings or move the sine start, and a linearisation under which its design
    has other gains. A linearisation the model lacks (Appendix II has two links) is skipped
    with a warning."""
    paper = READINGS["paper"]
    base = design_controller(controller, model, paper)
    out = []
    for name in readings:
        v = READINGS[name]
        if v.settings_for(controller) or v.sine_start != paper.sine_start:
            out.append(name)
        elif v.linearisation != paper.linearisation:
            try:
                other = design_controller(controller, model, v)
            except ValueError as err:
                warnings.warn(f"reading {name} skipped for {model.name}: {err}", stacklevel=2)
                continue
            if not np.array_equal(other.gain_vector(), base.gain_vector()):
                out.append(name)
    return tuple(out)


def _combinations(names: tuple[str, ...]) -> list[str]:
    """Every subset of ``names`` as a reading name ("paper" for the empty one), in order."""
    subsets = itertools.chain.from_iterable(itertools.combinations(names, k)
                                            for k in range(len(names) + 1))
    return ["+".join(s) or "paper" for s in subsets]


@dataclass
class _Group:
    """The runs of one law (controller, settings, linearisation) on one plant: one Simulator."""

    gravity: str
    controller: object
    scenarios: list = field(default_factory=list)   # (case, Scenario, theta)
    index: dict = field(default_factory=dict)        # (theta, x0, r) -> position


def _summary(metrics) -> dict:
    """A run's measures as in ``results.json`` (``error`` for a diverged prefix)."""
    error = None if metrics.completed else \
        f"diverged at t = {metrics.status.diverged_at:.4f} s ({metrics.status.reason})"
    return {**metrics.record(), "error": error}


def _plan(models: dict, settings: SearchSettings, runtime_gains: bool):
    """Jobs ``(gravity, controller, reading) -> {case: (group key, run position)}`` and the
    groups of runs that share a law (and, without ``runtime_gains``, its gains)."""
    groups: dict[tuple, _Group] = {}
    jobs: dict[tuple, dict] = {}
    relevant: dict[tuple, tuple] = {}
    for gname, model in models.items():
        for ctl in settings.controllers:
            relevant[(gname, ctl)] = relevant_readings(ctl, model, settings.readings)
            for rname in _combinations(relevant[(gname, ctl)]):
                reading = resolve_reading(rname)
                law = design_controller(ctl, model, reading)
                theta = law.gain_vector()
                key = (gname, ctl, repr(controller_settings(ctl, reading)), reading.linearisation,
                       b"" if runtime_gains else theta.tobytes())
                group = groups.setdefault(key, _Group(gname, law))
                cases = {}
                for case, scenario in paper_cases(model.n, sine_start=reading.sine_start).items():
                    run_key = (theta.tobytes(), scenario.x0.tobytes(),
                               reference_input(scenario).tobytes())
                    if run_key not in group.index:
                        group.index[run_key] = len(group.scenarios)
                        group.scenarios.append((case, scenario, theta))
                    cases[case] = (key, group.index[run_key])
                jobs[(gname, ctl, rname)] = cases
    return jobs, groups, relevant


def _simulate(models, groups, settings: SearchSettings, mode: EngineMode, runtime_gains: bool,
              progress, threads: int = WORKERS) -> tuple[dict, list]:
    """``{(group key, position): [summary per horizon]}`` and the backends used.

    The main thread builds one Simulator per group (compiling or loading its loop) while
    ``threads`` workers run the groups already built; each trajectory is measured in its
    worker and dropped, so memory holds one trajectory per worker.
    """
    sim_settings = SimulationSettings(dt=settings.dt, duration=settings.longest)
    backends, pending = set(), {}

    def run_group(sim, rows):
        def reduce(k, traj):
            metrics = measure_horizons(traj, rows[k][1], settings.horizons)
            if progress:
                progress(1)
            return [_summary(m) for m in metrics]
        theta = np.array([th for _, _, th in rows]) if runtime_gains else None
        return sim.simulate_batch([s.x0 for _, s, _ in rows], [reference_input(s) for _, s, _ in rows],
                                  theta=theta, reduce=reduce, threads=1)

    with ThreadPoolExecutor(max_workers=threads) as pool:
        for key, group in groups.items():
            sim = Simulator(models[group.gravity], group.controller, sim_settings, mode=mode,
                            runtime_gains=runtime_gains)
            backends.add(sim.backend)
            pending[key] = pool.submit(run_group, sim, group.scenarios)
        results = {(key, position): per_horizon for key, future in pending.items()
                   for position, per_horizon in enumerate(future.result())}
    return results, sorted(backends)


def _records(jobs, results, horizons) -> dict:
    """``{(gravity, controller, reading, horizon): [run record per case]}``."""
    out = {}
    for (gname, ctl, rname), cases in jobs.items():
        for j, horizon in enumerate(horizons):
            label = _label(gname, rname, horizon)
            out[(gname, ctl, rname, horizon)] = [
                {"case": case, "controller": ctl, "variant": label, "gravity": gname,
                 "reading": rname, "horizon": horizon, **results[where][j]}
                for case, where in cases.items()]
    return out


def _label(gravity: str, reading: str, horizon: float) -> str:
    return f"{gravity}/{reading}@{horizon:g}s"


def _project(full: tuple[str, ...], relevant: tuple[str, ...]) -> str:
    return "+".join(v for v in full if v in relevant) or "paper"


def _claims_under_readings(records, relevant, settings: SearchSettings) -> dict:
    """The claims' verdicts under every full reading (gravity x horizon x every subset of
    the readings), each controller's runs taken from its relevant part of the reading."""
    union = tuple(v for v in settings.readings
                  if any(v in r for r in relevant.values()))
    counts: dict = {}
    per_horizon: dict = {}
    per_gravity: dict = {}
    examples: dict = {}
    total = 0
    for gname in settings.gravity:
        for subset in _combinations(union):
            parts = () if subset == "paper" else tuple(subset.split("+"))
            for horizon in settings.horizons:
                label = _label(gname, subset, horizon)
                runs = []
                for ctl in settings.controllers:
                    own = _project(parts, relevant[(gname, ctl)])
                    runs += [{**r, "variant": label} for r in records[(gname, ctl, own, horizon)]]
                total += 1
                for claim, verdict in claim_verdicts(runs, label, horizon=horizon, dt=settings.dt).items():
                    counts.setdefault(claim, dict.fromkeys(VERDICTS, 0))[verdict] += 1
                    per_horizon.setdefault(claim, {}).setdefault(f"{horizon:g}", dict.fromkeys(VERDICTS, 0))[verdict] += 1
                    per_gravity.setdefault(claim, {}).setdefault(gname, dict.fromkeys(VERDICTS, 0))[verdict] += 1
                    if verdict in ("reproduced", "partly reproduced"):
                        examples.setdefault(claim, {}).setdefault(verdict, [])
                        if len(examples[claim][verdict]) < 3:
                            examples[claim][verdict].append(label)
    return {"readings": total, "verdicts": counts, "by_horizon": per_horizon,
            "by_gravity": per_gravity, "examples": examples}


def _spans(records, controllers, dt: float) -> dict:
    """Per controller, every value the paper reports with the range of ours over all readings
    and horizons: ``{ctl: [{"key", "paper", "min", "max", "undefined", "outside"}]}``.

    ``undefined`` counts the readings where the value does not exist within the horizon (a
    step time never reached, or a diverged run); ``outside`` is True when the paper's value
    lies outside ``[min, max]`` at the quantity's resolution floor, i.e. no searched reading
    gives it.
    """
    values: dict = {ctl: {} for ctl in controllers}
    undefined: dict = {ctl: {} for ctl in controllers}
    for (gname, ctl, rname, horizon), runs in records.items():
        ours = reproduced_values(runs, ctl, runs[0]["variant"])
        for key in paper_values(ctl):
            v = ours.get(key)
            if v is None:
                undefined[ctl][key] = undefined[ctl].get(key, 0) + 1
            else:
                values[ctl].setdefault(key, []).append(v)
    out = {}
    for ctl in controllers:
        rows = []
        for key, paper in paper_values(ctl).items():
            seen = values[ctl].get(key, [])
            low, high = (min(seen), max(seen)) if seen else (None, None)
            inside = bool(seen) and (resolved(low, key[3], dt) <= resolved(paper, key[3], dt)
                                     <= resolved(high, key[3], dt))
            rows.append({"key": "/".join(key[1:3]) + f"/{key[3]}", "paper": paper, "min": low,
                         "max": high, "undefined": undefined[ctl].get(key, 0), "outside": not inside})
        out[ctl] = rows
    return out


def _energy_ranges(records) -> dict:
    """``{controller: {gravity: {case: [min, max]}}}`` of the total ECI over every reading and
    horizon of that convention (N^2 m^2 s), diverged runs left out."""
    out: dict = {}
    for (gname, ctl, _, _), runs in records.items():
        for r in runs:
            if r["eci_total"] is None:
                continue
            span = out.setdefault(ctl, {}).setdefault(gname, {}).setdefault(r["case"], [math.inf, -math.inf])
            span[0], span[1] = min(span[0], r["eci_total"]), max(span[1], r["eci_total"])
    return out


def search_readings(base_model: str, settings: SearchSettings, *, mode: EngineMode = "auto",
                    progress=None) -> dict:
    """Run every reading and score it; returns the search's ``results.json`` content.

    Parameters
    ----------
    base_model : str
        Generated model of the paper's convention (``"arm2"``); the hanging and upright
        conventions load ``<base_model>_hanging`` and ``<base_model>_upright``.
    progress : callable, optional
        ``progress(total)`` is called once the runs are planned and returns a callable
        that is called with 1 after each run (from worker threads).

    Returns
    -------
    dict
        ``config``; ``readings`` (controller, gravity, reading, horizon, distance), sorted;
        ``closest`` (the ``top`` closest per controller); ``claims`` (verdict counts under
        every full reading); ``gravity_reference_eci`` (per convention, case and horizon);
        ``spans`` (the range of each of the paper's values over every reading);
        ``eci_ranges`` (total ECI per convention and case over its readings) beside
        ``paper_eci_total`` (Appendix IV); ``runs``
        (every case's measures per reading and horizon).
    """
    models = {g: load_convention(base_model, GRAVITY[g]) for g in settings.gravity}
    # gains are runtime inputs of a compiled loop, so readings that change only gains share
    # one library; the VM has nothing to compile, and there each gain set is its own function
    runtime_gains = mode != "vm" and find_compiler() is not None
    jobs, groups, relevant = _plan(models, settings, runtime_gains)
    tick = progress(sum(len(g.scenarios) for g in groups.values())) if progress else None
    results, backends = _simulate(models, groups, settings, mode, runtime_gains, tick)
    records = _records(jobs, results, settings.horizons)
    readings = []
    for (gname, ctl, rname, horizon), runs in records.items():
        d = distance_to_paper(runs, ctl, runs[0]["variant"], dt=settings.dt, horizon=horizon)
        readings.append({"controller": ctl, "gravity": gname, "variant": rname,
                         "horizon": horizon, "distance": d})
    order = {c: i for i, c in enumerate(settings.controllers)}
    readings.sort(key=lambda r: (order[r["controller"]], r["gravity"], r["variant"], r["horizon"]))

    def score(r):
        best = r["distance"]["median_log10"]["all"]
        return (math.inf if best is None else best, r["gravity"], r["variant"], r["horizon"])

    closest = {ctl: sorted((r for r in readings if r["controller"] == ctl), key=score)[: settings.top]
               for ctl in settings.controllers}
    scenarios = paper_cases(next(iter(models.values())).n)
    floor = {g: {case: dict(zip((f"{h:g}" for h in settings.horizons),
                                gravity_reference_eci_at(models[g], scenarios[case],
                                                         settings.dt, settings.horizons)))
                 for case in CASE_NAMES}
             for g in settings.gravity}
    return {
        "config": {"model": base_model, "dt": settings.dt, "horizons": list(settings.horizons),
                   "gravity_floor_dt": settings.dt,
                   "controllers": list(settings.controllers),
                   "gravity": {g: GRAVITY[g].description for g in settings.gravity},
                   "variants": {v: READINGS[v].description for v in settings.readings},
                   "relevant_variants": {f"{g}/{c}": list(r) for (g, c), r in relevant.items()},
                   "runs_simulated": sum(len(g.scenarios) for g in groups.values()),
                   "laws": len(groups), "backend": backends},
        "readings": readings,
        "closest": closest,
        "claims": _claims_under_readings(records, relevant, settings),
        "gravity_reference_eci": floor,
        "spans": _spans(records, settings.controllers, settings.dt),
        "eci_ranges": _energy_ranges(records),
        "paper_eci_total": {ctl: {case: per_ctl[ctl] for case, per_ctl in paper_tables()["eci_total"].items()}
                            for ctl in settings.controllers},
        "runs": [r for runs in records.values() for r in runs],
    }



def run(spec: SearchSettings, *, progress=None) -> ReadingsResult:
    """The search of ``spec`` (:func:`search_readings` on ``spec.model`` with ``spec.mode``)."""
    import time

    start = time.perf_counter()
    data = search_readings(spec.model, spec, mode=spec.mode, progress=progress)
    return ReadingsResult(spec=spec, data=data, seconds=time.perf_counter() - start)

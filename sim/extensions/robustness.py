"""Monte Carlo robustness and chattering of the controllers (``python -m sim.robustness``).

Controllers are designed on the nominal model. They then run against perturbed plants,
torque disturbances and measurement noise, drawn by :mod:`sim.perturbations` (seeded,
with the same draws for every controller and case). For each case and controller the
study reports MSE, ECI, the maximum error after settling (``max |e|`` over the second
half of the run) and chattering (total variation of u per second, sign changes and
reversals of u per second). It gives the median and the 5-95 % range, box plots, a
boundary-layer sweep (:mod:`sim.boundary_layer`) and ``robustness.json`` with every
sample's inputs and outputs. A sample that diverges is recorded as diverged, with its
inputs, and counted.

Work is split into chunks of samples. Locally each chunk runs on threads; with
``--scheduler tcp://HOST:PORT`` the chunks are Dask tasks. A chunk's numbers depend
only on its sample indices, so both ways give identical results.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sim.checks import check_choice
from sim.engine.batch import lockstep
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import Lanes, SimulationSettings
from sim.engine.simulator import Simulator
from sim.extensions.perturbations import NoiseStream, PerturbationSettings, draw_samples
from sim.model import load_model
from sim.scenarios import paper_cases
from sim.study.report import grid, num
from sim.study.runner import design_controller
from sim.study.variants import resolve_variant

__all__ = ["RobustnessSpec", "evaluate_chunk", "run_robustness", "summarise_runs", "format_table",
           "samples_of"]

@dataclass(frozen=True)
class RobustnessSpec:
    """Everything a worker needs to rebuild a chunk of the study (plain, picklable data).

    ``lanes`` chooses the engine: ``"fast"`` SIMD lanes with vector math (the default),
    ``"exact"`` lanes that equal the scalar engine bit for bit, ``"off"`` one run at a time.
    """

    model: str = "arm2"
    variant: str = "paper"
    dt: float = 1e-4
    duration: float = 10.0
    samples: int = 1000
    seed: int = 0
    perturbation: PerturbationSettings = PerturbationSettings()
    lanes: Lanes = "fast"
    hardware: HardwareProfile = HardwareProfile()

    def __post_init__(self):
        if self.samples < 1:
            raise ValueError(f"samples = {self.samples!r} must be >= 1")
        check_choice("RobustnessSpec", "lanes", self.lanes, Lanes)
        SimulationSettings(dt=self.dt, duration=self.duration)
        resolve_variant(self.variant)

    @property
    def settings(self) -> SimulationSettings:
        return SimulationSettings(dt=self.dt, duration=self.duration)


@lru_cache(maxsize=8)
def samples_of(spec: RobustnessSpec):
    """The drawn samples of ``spec`` (drawn once per process)."""
    return draw_samples(load_model(spec.model), spec.perturbation, spec.samples, spec.seed)


@lru_cache(maxsize=16)
def _simulator(spec: RobustnessSpec, controller: str) -> Simulator:
    model = load_model(spec.model)
    ctl = design_controller(controller, model, resolve_variant(spec.variant))
    return Simulator(model, ctl, spec.settings, exogenous=True, disturbance=True,
                     hardware=spec.hardware)


def _summary(m) -> dict:
    """One sample's record in robustness.json from its run's measures."""
    if not m.completed:
        return {"diverged": True, "diverged_at": m.status.diverged_at}
    return {"diverged": False, "mse": m.mse.tolist(), "eci": m.eci.tolist(),
            "max_error": m.max_error.tolist(), **{k: v.tolist() for k, v in m.chattering.items()}}


def evaluate_chunk(spec: RobustnessSpec, cases, controllers, indices: list[int],
                   threads: int = 1) -> dict:
    """``{controller: {case: [summary per index]}}`` for the given sample indices.

    The samples run W at a time in the SIMD lanes of :mod:`sim.engine.batch` (lane ``l`` of
    every controller's and case's group is the same sample), in lockstep chunk by chunk, so
    that each sample's noise is drawn once per chunk and shared by its runs of every
    controller and case: the paired design, and most of the sampling cost saved. Blocks of
    samples spread over ``threads``; every number depends only on its sample.
    """
    model = load_model(spec.model)
    scenarios = paper_cases(model.n, sine_start=resolve_variant(spec.variant).sine_start)
    sims = {ctl: _simulator(spec, ctl) for ctl in controllers}
    backends = {ctl: None if spec.lanes == "off" else sim.lanes(spec.lanes)
                for ctl, sim in sims.items()}
    dt, n = spec.settings.dt, model.n
    samples = samples_of(spec)

    def inputs(sim, case, sample):
        sc = scenarios[case]
        return sim.prepare(sc.x0, sc.reference_vector(), p=sample.p, d=sample.d)

    def stream(sample):
        return NoiseStream(spec.perturbation, sample.noise_seed, n, dt)

    def block(members: list[int]) -> dict:
        chosen = [samples[i] for i in members]
        if any(b is None for b in backends.values()):  # no compiler: one run at a time
            return {(ctl, case): [_summary(sim.run(inputs(sim, case, s), stream(s),
                                                   record=False).metrics) for s in chosen]
                    for ctl, sim in sims.items() for case in cases}
        streams = [stream(s) for s in chosen]
        groups = [(sims[ctl], backends[ctl], [inputs(sims[ctl], case, s) for s in chosen])
                  for ctl in controllers for case in cases]
        metrics = lockstep(groups, lambda start, count: [st(start, count) for st in streams])
        keys = [(ctl, case) for ctl in controllers for case in cases]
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


def _chunks(samples: int, size: int) -> list[list[int]]:
    return [list(range(i, min(i + size, samples))) for i in range(0, samples, size)]


def run_robustness(spec: RobustnessSpec, cases, controllers, *, scheduler: str | None = None,
                   chunk: int = 32, threads: int = 2, progress=None) -> dict:
    """``{controller: {case: [summary per sample]}}``, locally or on a Dask cluster.

    ``progress(runs)``, if given, is called with the number of runs each finished chunk held.
    """
    jobs = _chunks(spec.samples, chunk)
    per_sample_runs = len(cases) * len(controllers)
    out = {ctl: {case: [None] * spec.samples for case in cases} for ctl in controllers}

    def store(idx, result):
        for ctl in controllers:
            for case in cases:
                for i, summary in zip(idx, result[ctl][case]):
                    out[ctl][case][i] = summary
        if progress is not None:
            progress(len(idx) * per_sample_runs)

    if scheduler is None:
        for idx in jobs:
            store(idx, evaluate_chunk(spec, cases, controllers, idx, threads))
    else:
        from dask.distributed import Client, as_completed

        with Client(scheduler) as client:
            futures = {client.submit(evaluate_chunk, spec, list(cases), list(controllers), idx, 1,
                                     pure=False): idx for idx in jobs}
            for future in as_completed(futures):
                store(futures[future], future.result())
    return out


def summarise_runs(runs: dict) -> list[dict]:
    """Median and 5-95 % range per (controller, case) of each metric (summed over links
    for ECI and the chattering rates, per link for MSE, max over links for max error)."""
    rows = []
    for ctl, per_case in runs.items():
        for case, summaries in per_case.items():
            ok = [s for s in summaries if not s["diverged"]]
            row = {"controller": ctl, "case": case, "samples": len(summaries),
                   "diverged": len(summaries) - len(ok)}
            if ok:
                values = {
                    **{f"mse_link{i + 1}": [s["mse"][i] for s in ok] for i in range(len(ok[0]["mse"]))},
                    "eci_total": [sum(s["eci"]) for s in ok],
                    "max_error": [max(s["max_error"]) for s in ok],
                    "tv_rate": [sum(s["tv_rate"]) for s in ok],
                    "sign_change_rate": [sum(s["sign_change_rate"]) for s in ok],
                    "reversal_rate": [sum(s["reversal_rate"]) for s in ok],
                }
                for key, v in values.items():
                    p5, med, p95 = np.percentile(v, [5, 50, 95])
                    row[key] = {"median": float(med), "p5": float(p5), "p95": float(p95)}
            rows.append(row)
    return rows


def format_table(rows: list[dict]) -> str:
    """Median [5 %, 95 %] per controller and case."""
    keys = [k for k in rows[0] if isinstance(rows[0][k], dict)] if rows else []
    body = []
    for r in rows:
        cells = [f"{num(r[k]['median'], 3)} [{num(r[k]['p5'], 3)}, {num(r[k]['p95'], 3)}]"
                 if k in r else "-" for k in keys]
        body.append([r["case"], r["controller"], f"{r['diverged']}/{r['samples']}", *cells])
    units = {"eci_total": "ECI (N^2m^2s)", "max_error": "max |e| after T/2 (rad)",
             "tv_rate": "TV(u)/s (N m/s)", "sign_change_rate": "sign chg/s",
             "reversal_rate": "reversals/s"}
    header = ["Case", "Controller", "diverged", *[units.get(k, k.replace("mse_", "MSE ") + " (rad^2)")
                                                  for k in keys]]
    return "Robustness: median [5 %, 95 %] over the samples\n" + grid(header, body)

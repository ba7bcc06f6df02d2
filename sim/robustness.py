"""``python -m sim.robustness``: Monte Carlo robustness and chattering of the three controllers.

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

import argparse
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from sim.controllers import registry
from sim.engine import SimulationSettings
from sim.metrics import chattering, eci, max_error_after, mse
from sim.model import load_model
from sim.perturbations import PerturbationSettings, draw_samples, noise_record
from sim.results import write_json
from sim.scenarios import CASE_NAMES, paper_cases
from sim.simulator import Simulator, first_divergence
from sim.study import design_controller
from sim.variants import VARIANTS, resolve_variant

__all__ = ["RobustnessSpec", "evaluate_chunk", "run_robustness", "summarise_runs", "main"]


@dataclass(frozen=True)
class RobustnessSpec:
    """Everything a worker needs to rebuild a chunk of the study (plain, picklable data)."""

    model: str = "arm2"
    variant: str = "paper"
    dt: float = 1e-4
    duration: float = 10.0
    samples: int = 1000
    seed: int = 0
    perturbation: PerturbationSettings = PerturbationSettings()

    def __post_init__(self):
        if self.samples < 1:
            raise ValueError(f"samples = {self.samples!r} must be >= 1")
        SimulationSettings(dt=self.dt, duration=self.duration)
        resolve_variant(self.variant)

    @property
    def settings(self) -> SimulationSettings:
        return SimulationSettings(dt=self.dt, duration=self.duration)


@lru_cache(maxsize=8)
def _samples(spec: RobustnessSpec):
    return draw_samples(load_model(spec.model), spec.perturbation, spec.samples, spec.seed)


@lru_cache(maxsize=16)
def _simulator(spec: RobustnessSpec, controller: str) -> Simulator:
    model = load_model(spec.model)
    ctl = design_controller(controller, model, resolve_variant(spec.variant))
    return Simulator(model, ctl, spec.settings, exogenous=True)


def _summary(scenario, traj, settings: SimulationSettings) -> dict:
    when = first_divergence(traj, settings.divergence_bound)
    if when is not None:
        return {"diverged": True, "diverged_at": when}
    q_ref = scenario.reference_angles(traj.t)
    e = q_ref - traj.q
    dt = settings.dt
    rates = chattering(traj.u, dt)
    return {"diverged": False, "mse": mse(e).tolist(), "eci": eci(traj.u, dt).tolist(),
            "max_error": max_error_after(traj.t, e, settings.duration / 2).tolist(),
            **{k: v.tolist() for k, v in rates.items()}}


def evaluate_chunk(spec: RobustnessSpec, cases, controllers, indices: list[int],
                   threads: int = 1) -> dict:
    """``{controller: {case: [summary per index]}}`` for the given sample indices.

    Each sample's noise record is drawn once and shared by its runs of every
    controller and case, which is both the paired design and most of the
    sampling cost saved.
    """
    model = load_model(spec.model)
    scenarios = paper_cases(model.n, sine_start=resolve_variant(spec.variant).sine_start)
    sims = {ctl: _simulator(spec, ctl) for ctl in controllers}
    settings = spec.settings

    def one(i: int) -> dict:
        sample = _samples(spec)[i]
        w = noise_record(spec.perturbation, sample.noise_seed, settings.steps, model.n, settings.dt)
        out = {}
        for ctl, sim in sims.items():
            for case in cases:
                sc = scenarios[case]
                traj = sim.simulate(sc.x0, sc.reference_vector(), p=sample.p, d=sample.d, w=w)
                out[(ctl, case)] = _summary(sc, traj, settings)
        return out

    if threads > 1 and len(indices) > 1:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            per_sample = list(pool.map(one, indices))
    else:
        per_sample = [one(i) for i in indices]
    return {ctl: {case: [r[(ctl, case)] for r in per_sample] for case in cases} for ctl in controllers}


def _chunks(samples: int, size: int) -> list[list[int]]:
    return [list(range(i, min(i + size, samples))) for i in range(0, samples, size)]


def _progress(done: int, total: int, start: float) -> None:
    bar = "#" * int(30 * done / total)
    elapsed = time.perf_counter() - start
    eta = elapsed / done * (total - done) if done else float("nan")
    print(f"\r[{bar:<30}] {done}/{total} runs  {elapsed:5.0f} s elapsed  ~{eta:4.0f} s left",
          end="", file=sys.stderr, flush=True)


def run_robustness(spec: RobustnessSpec, cases, controllers, *, scheduler: str | None = None,
                   chunk: int = 20, threads: int = 2, progress: bool = True) -> dict:
    """``{controller: {case: [summary per sample]}}``, locally or on a Dask cluster."""
    jobs = _chunks(spec.samples, chunk)
    per_sample_runs = len(cases) * len(controllers)
    total, done, start = spec.samples * per_sample_runs, 0, time.perf_counter()
    out = {ctl: {case: [None] * spec.samples for case in cases} for ctl in controllers}

    def store(idx, result):
        nonlocal done
        for ctl in controllers:
            for case in cases:
                for i, summary in zip(idx, result[ctl][case]):
                    out[ctl][case][i] = summary
        done += len(idx) * per_sample_runs
        if progress:
            _progress(done, total, start)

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
    if progress:
        print(file=sys.stderr)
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
    from sim.report import grid, num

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


def _parser() -> argparse.ArgumentParser:
    controllers = list(registry())
    d = PerturbationSettings()
    parser = argparse.ArgumentParser(prog="python -m sim.robustness", description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=1000, help="samples per controller and case (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every draw (default 0)")
    parser.add_argument("--out", type=Path, default=Path("results/robustness"), help="output directory")
    parser.add_argument("--scheduler", default=None, metavar="ADDR",
                        help="Dask scheduler, e.g. tcp://HOST:PORT (default: local threads)")
    parser.add_argument("--case", nargs="+", default=list(CASE_NAMES), choices=CASE_NAMES, metavar="CASE")
    parser.add_argument("--controller", nargs="+", default=controllers, choices=controllers, metavar="NAME")
    parser.add_argument("--variant", default="paper", help=f"reading of the paper, from {sorted(VARIANTS)}")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time in s (default 10)")
    parser.add_argument("--dt", type=float, default=1e-4, help="control step in s (default 1e-4)")
    parser.add_argument("--percent", type=float, default=d.percent, help="mass and length spread P in %% (default 20)")
    parser.add_argument("--payload", type=float, default=d.payload, help="maximum tip payload in kg (default 1)")
    parser.add_argument("--sigma-q", type=float, default=d.sigma_q, help="angle noise sigma in rad (default 1e-3)")
    parser.add_argument("--sigma-dq", type=float, default=d.sigma_dq, help="rate noise sigma in rad/s (default 1e-2)")
    parser.add_argument("--step-torque", type=float, default=d.step_torque, help="step disturbance bound, N m (default 2)")
    parser.add_argument("--sine-torque", type=float, default=d.sine_torque, help="sine disturbance bound, N m (default 1)")
    parser.add_argument("--noise-torque", type=float, default=d.noise_torque, help="band-limited torque noise RMS, N m (default 0.5)")
    parser.add_argument("--noise-cutoff", type=float, default=d.noise_cutoff_hz, help="its cutoff in Hz (default 5)")
    parser.add_argument("--phi", type=float, nargs="*", default=None,
                        help="boundary layers for the sweep (default 1e-3 ... 1); none to skip")
    parser.add_argument("--threads", type=int, default=2, help="local threads (default 2)")
    parser.add_argument("--no-plots", action="store_true")
    return parser


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    checks = {"--samples": (args.samples, args.samples >= 1, ">= 1"),
              "--percent": (args.percent, 0 <= args.percent < 100, "in [0, 100)"),
              "--payload": (args.payload, args.payload >= 0, ">= 0"),
              "--sigma-q": (args.sigma_q, args.sigma_q >= 0, ">= 0"),
              "--sigma-dq": (args.sigma_dq, args.sigma_dq >= 0, ">= 0"),
              "--step-torque": (args.step_torque, args.step_torque >= 0, ">= 0"),
              "--sine-torque": (args.sine_torque, args.sine_torque >= 0, ">= 0"),
              "--noise-torque": (args.noise_torque, args.noise_torque >= 0, ">= 0"),
              "--noise-cutoff": (args.noise_cutoff, args.noise_cutoff > 0, "> 0"),
              "--threads": (args.threads, args.threads >= 1, ">= 1")}
    for name, (value, ok, allowed) in checks.items():
        if not ok or (isinstance(value, float) and not math.isfinite(value)):
            parser.error(f"argument {name}: {value!r} must be {allowed}")
    if args.phi is not None and any(not (math.isfinite(v) and v > 0) for v in args.phi):
        parser.error(f"argument --phi: every boundary layer must be finite and > 0, got {args.phi}")
    try:
        perturbation = PerturbationSettings(
            percent=args.percent, payload=args.payload, step_torque=args.step_torque,
            sine_torque=args.sine_torque, noise_torque=args.noise_torque,
            noise_cutoff_hz=args.noise_cutoff, sigma_q=args.sigma_q, sigma_dq=args.sigma_dq)
        spec = RobustnessSpec(variant=args.variant, dt=args.dt, duration=args.duration,
                              samples=args.samples, seed=args.seed, perturbation=perturbation)
    except ValueError as err:
        parser.error(str(err))

    start = time.perf_counter()
    runs = run_robustness(spec, args.case, args.controller, scheduler=args.scheduler,
                          threads=args.threads)
    elapsed = time.perf_counter() - start
    table = summarise_runs(runs)
    data = {"config": {**asdict(spec), "cases": args.case, "controllers": args.controller,
                       "scheduler": args.scheduler or "local threads",
                       "max_error_from_s": spec.duration / 2,
                       "units": {"mse": "rad^2", "eci": "N^2 m^2 s", "max_error": "rad",
                                 "tv_rate": "N m/s", "sign_change_rate": "1/s", "reversal_rate": "1/s"}},
            "samples": [s.as_dict() for s in _samples(spec)], "runs": runs, "table": table,
            "seconds": elapsed}
    print(format_table(table))
    phis = [1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0] if args.phi is None else args.phi
    sweep_controllers = [c for c in args.controller if c in ("ismc", "oismc")]
    if phis and sweep_controllers:
        from sim.boundary_layer import format_sweep, phi_sweep

        data["phi_sweep"] = phi_sweep(spec, args.case, sweep_controllers, phis)
        print("\n" + format_sweep(data["phi_sweep"]))
    write_json(args.out / "robustness.json", data)
    if not args.no_plots:
        from sim.plots import write_phi_figure, write_robustness_figure

        names = [write_robustness_figure(args.out, data)]
        if "phi_sweep" in data:
            names.append(write_phi_figure(args.out, data["phi_sweep"]))
        print("figures: " + ", ".join(names))
    total = spec.samples * len(args.case) * len(args.controller)
    print(f"\n{total} runs in {elapsed:.1f} s; results: {args.out / 'robustness.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

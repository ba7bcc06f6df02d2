"""``python -m sim.tune``: tune OISMC's weights for least energy at ISMC's accuracy.

The paper ends by saying that OISMC's energy "can be further reduced by applying
optimization algorithms in tuning the weighting matrices". This does it. The problem is

    minimise   sum over cases of ECI_total(OISMC(Q_o, R_o, delta_o))
    subject to MSE_i(OISMC, case) <= MSE_i(ISMC, case) for every case and link i,

over diagonal ``Q_o`` (2n entries), ``R_o`` (n) and ``delta_o`` (n), searched in log10
space. The optimiser is SciPy's ``differential_evolution`` (seeded) with the MSE
conditions as a ``NonlinearConstraint``. Each candidate's gain
``K = lqr(A, B, Q_o, R_o)`` is computed in NumPy and passed to one compiled closed
loop as runtime gains, so no candidate compiles anything. Only feasible candidates
can become "best". The result is then checked on perturbed plants (masses and
lengths within +-P %, a tip payload 0-M kg), where each controller keeps its
nominal design.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

from sim.controllers.base import lqr_gain
from sim.engine import SimulationSettings
from sim.linearisation import operating_point_model
from sim.model import load_model
from sim.perturbations import PerturbationSettings, draw_samples
from sim.results import write_json
from sim.scenarios import CASE_NAMES, paper_cases
from sim.simulator import Simulator
from sim.study import design_controller, tracking_cost
from sim.variants import VARIANTS, resolve_variant

__all__ = ["Optimum", "optimise", "OISMCTuningProblem", "robustness_check", "main"]


@dataclass
class Optimum:
    """Result of :func:`optimise`.

    Attributes
    ----------
    x : ndarray or None
        Best feasible point (None if no evaluated point was feasible).
    objective : float
        Objective at ``x`` (inf if none feasible).
    history : list of dict
        Per generation: evaluations so far, best feasible objective so far.
    evaluations : int
    """

    x: np.ndarray | None
    objective: float
    history: list = field(default_factory=list)
    evaluations: int = 0


def optimise(evaluate, bounds, *, seed: int, maxiter: int, popsize: int,
             progress=None, x0=None) -> Optimum:
    """Minimise ``objective`` subject to ``violations <= 0`` with differential evolution.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x) -> (objective, violations)``, violations an array that must be
        <= 0 everywhere. Each distinct ``x`` is evaluated once (memoised).
    bounds : list of (low, high)
    seed, maxiter, popsize : int
        Passed to ``scipy.optimize.differential_evolution``.
    progress : callable, optional
        ``progress(generation, maxiter, best_objective)`` after each generation.
    x0 : array_like, optional
        A point included in the initial population (e.g. the paper's weights).
    """
    memo: dict[bytes, tuple[float, np.ndarray]] = {}
    best = {"x": None, "f": math.inf}
    history = []

    def cached(x):
        key = np.asarray(x, dtype=float).tobytes()
        if key not in memo:
            f, v = evaluate(np.asarray(x, dtype=float))
            v = np.atleast_1d(np.asarray(v, dtype=float))
            memo[key] = (float(f), v)
            if np.all(v <= 0) and f < best["f"]:
                best["x"], best["f"] = np.array(x, dtype=float), float(f)
        return memo[key]

    def callback(*_args, **_kwargs):
        history.append({"generation": len(history) + 1, "evaluations": len(memo),
                        "best_feasible_objective": best["f"]})
        if progress is not None:
            progress(len(history), maxiter, best["f"])

    constraint = NonlinearConstraint(lambda x: cached(x)[1], -np.inf, 0.0)
    differential_evolution(lambda x: cached(x)[0], bounds, constraints=(constraint,), seed=seed,
                           maxiter=maxiter, popsize=popsize, polish=False, tol=0.0,
                           callback=callback, x0=x0, init="sobol")
    return Optimum(x=best["x"], objective=best["f"], history=history, evaluations=len(memo))


class OISMCTuningProblem:
    """Energy of OISMC over the cases, and its MSE against ISMC's, for log10 weights.

    ``x = log10([diag Q_o (2n), diag R_o (n), delta_o (n)])``.
    """

    def __init__(self, model, variant, settings: SimulationSettings, cases=CASE_NAMES):
        self.model, self.settings, self.variant = model, settings, variant
        self.n = model.n
        scenarios = paper_cases(model.n, sine_start=variant.sine_start)
        self.cases = [scenarios[c] for c in cases]
        self.linear = operating_point_model(model, variant.linearisation)
        self.paper_oismc = design_controller("oismc", model, variant)
        self.simulator = Simulator(model, self.paper_oismc, settings, runtime_gains=True)
        ismc = Simulator(model, design_controller("ismc", model, variant), settings)
        self.ismc_mse, self.ismc_eci = self._measure(ismc, None)
        st = self.paper_oismc.settings
        self.paper_x = np.log10(np.r_[np.full(2 * self.n, st.q_weight), np.full(self.n, st.r_weight),
                                      np.full(self.n, st.delta)])

    @property
    def bounds(self) -> list[tuple[float, float]]:
        """log10 ranges: Q_o in [1e-2, 1e6], R_o in [1e-4, 10], delta_o in [1e-2, 1e2]."""
        return [(-2.0, 6.0)] * (2 * self.n) + [(-4.0, 1.0)] * self.n + [(-2.0, 2.0)] * self.n

    def gains(self, x) -> np.ndarray:
        """OISMC gain vector ``theta = [vec K, delta]`` for the log10 weights ``x``."""
        w = 10.0 ** np.asarray(x, dtype=float)
        n = self.n
        K = lqr_gain(self.linear.A, self.linear.B, np.diag(w[: 2 * n]), np.diag(w[2 * n: 3 * n]))
        return self.paper_oismc.with_gains(K=K, delta=w[3 * n:, None]).gain_vector()

    def _measure(self, simulator, theta, p=None):
        dt = self.settings.dt

        def summary(k, traj):
            return tracking_cost(self.cases[k % len(self.cases)], traj, dt)

        kwargs = {} if theta is None else {"theta": theta}
        out = simulator.simulate_batch([c.x0 for c in self.cases], [c.reference_vector() for c in self.cases],
                                       p=p, reduce=summary, **kwargs)
        return np.array([m for m, _ in out]), np.array([e for _, e in out])

    def evaluate(self, x):
        """``(sum of total ECI, MSE / MSE_ISMC - 1 per case and link)``."""
        m, e = self._measure(self.simulator, self.gains(x))
        return float(e.sum()), (m / self.ismc_mse - 1.0).ravel()

    def report(self, x) -> dict:
        """MSE and ECI per case of ISMC, the paper's OISMC and OISMC at ``x``."""
        out = {}
        for label, theta in (("oismc_paper", self.gains(self.paper_x)), ("oismc_tuned", self.gains(x))):
            m, e = self._measure(self.simulator, theta)
            out[label] = {"mse": m.tolist(), "eci": e.tolist(), "eci_total": float(e.sum())}
        out["ismc"] = {"mse": self.ismc_mse.tolist(), "eci": self.ismc_eci.tolist(),
                       "eci_total": float(self.ismc_eci.sum())}
        return out


def robustness_check(problem: OISMCTuningProblem, x, samples: int, seed: int,
                     percent: float = 20.0, payload: float = 1.0) -> dict:
    """Paper OISMC, tuned OISMC and ISMC on the same perturbed plants (masses and lengths
    within +-percent, tip payload 0..payload kg, drawn by :mod:`sim.perturbations`, no
    disturbance or noise): medians, and how often each OISMC keeps MSE <= ISMC's on that
    plant (every case and link)."""
    plants = PerturbationSettings(**{**asdict(PerturbationSettings.none()), "percent": percent,
                                     "payload": payload})
    P = np.array([s.p for s in draw_samples(problem.model, plants, samples, seed)])
    n_cases = len(problem.cases)
    rows = np.repeat(P, n_cases, axis=0)  # run k uses plant k // n_cases, case k % n_cases
    X0 = np.tile([c.x0 for c in problem.cases], (samples, 1))
    R = np.tile([c.reference_vector() for c in problem.cases], (samples, 1))
    dt = problem.settings.dt

    def summary(k, traj):
        return tracking_cost(problem.cases[k % n_cases], traj, dt)

    def measure(sim, theta=None):
        kwargs = {} if theta is None else {"theta": theta}
        out = sim.simulate_batch(X0, R, p=rows, reduce=summary, **kwargs)
        m = np.array([a for a, _ in out]).reshape(samples, n_cases, problem.n)
        e = np.array([b for _, b in out]).reshape(samples, n_cases, problem.n)
        return m, e

    ismc_sim = Simulator(problem.model, design_controller("ismc", problem.model, problem.variant),
                         problem.settings)
    results = {"samples": samples, "seed": seed, "percent": percent, "payload_kg": payload}
    m_ismc, e_ismc = measure(ismc_sim)
    results["ismc"] = {"median_eci_total": float(np.median(e_ismc.sum(axis=(1, 2))))}
    for label, theta in (("oismc_paper", problem.gains(problem.paper_x)), ("oismc_tuned", problem.gains(x))):
        m, e = measure(problem.simulator, theta)
        keeps = np.all(m <= m_ismc, axis=(1, 2))
        results[label] = {"median_eci_total": float(np.median(e.sum(axis=(1, 2)))),
                          "fraction_mse_within_ismc": float(keeps.mean()),
                          "median_eci_saving_vs_ismc_percent":
                              float(np.median(100 * (1 - e.sum(axis=(1, 2)) / e_ismc.sum(axis=(1, 2)))))}
    return results


def _progress(generation: int, total: int, best: float) -> None:
    bar = "#" * int(30 * generation / total)
    best_text = "none feasible yet" if math.isinf(best) else f"best ECI {best:.6g}"
    print(f"\r[{bar:<30}] generation {generation}/{total}  {best_text}", end="", file=sys.stderr,
          flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim.tune",
                                     description="Tune OISMC's Q_o, R_o, delta_o for least energy "
                                                 "at ISMC's MSE.")
    parser.add_argument("--variant", default="paper", help=f"reading of the paper, from {sorted(VARIANTS)}")
    parser.add_argument("--seed", type=int, default=0, help="optimiser and sampling seed (default 0)")
    parser.add_argument("--maxiter", type=int, default=40, help="generations (default 40)")
    parser.add_argument("--popsize", type=int, default=8, help="population per dimension (default 8)")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time in s (default 10)")
    parser.add_argument("--dt", type=float, default=1e-4, help="control step in s (default 1e-4)")
    parser.add_argument("--samples", type=int, default=100,
                        help="perturbed plants for the robustness check (default 100, 0 to skip)")
    parser.add_argument("--out", type=Path, default=Path("results/tune"), help="output directory")
    parser.add_argument("--no-plots", action="store_true")
    args = parser.parse_args(argv)
    for name in ("maxiter", "popsize"):
        if getattr(args, name) < 1:
            parser.error(f"argument --{name}: must be >= 1, got {getattr(args, name)}")
    if args.samples < 0:
        parser.error(f"argument --samples: must be >= 0, got {args.samples}")
    try:
        variant = resolve_variant(args.variant)
        settings = SimulationSettings(dt=args.dt, duration=args.duration)
    except ValueError as err:
        parser.error(str(err))

    start = time.perf_counter()
    model = load_model("arm2")
    problem = OISMCTuningProblem(model, variant, settings)
    result = optimise(problem.evaluate, problem.bounds, seed=args.seed, maxiter=args.maxiter,
                      popsize=args.popsize, progress=_progress, x0=problem.paper_x)
    print(file=sys.stderr)
    data = {"config": {"variant": variant.name, "seed": args.seed, "maxiter": args.maxiter,
                       "popsize": args.popsize, "dt": settings.dt, "duration": settings.duration,
                       "objective": "sum over cases I-III of total ECI (N^2 m^2 s)",
                       "constraint": "MSE of OISMC <= MSE of ISMC for every case and link",
                       "search": "log10 of diag Q_o (4), diag R_o (2), delta_o (2)"},
            "evaluations": result.evaluations, "history": result.history, "feasible": result.x is not None}
    if result.x is None:
        print("no feasible weights found: OISMC never reached ISMC's MSE in every case")
    else:
        w = 10.0 ** result.x
        n = model.n
        data["weights"] = {"Q_o": w[: 2 * n].tolist(), "R_o": w[2 * n: 3 * n].tolist(),
                           "delta_o": w[3 * n:].tolist()}
        data["gains"] = problem.gains(result.x).tolist()
        data["nominal"] = problem.report(result.x)
        nominal = data["nominal"]
        saving_paper = 100 * (1 - nominal["oismc_tuned"]["eci_total"] / nominal["oismc_paper"]["eci_total"])
        saving_ismc = 100 * (1 - nominal["oismc_tuned"]["eci_total"] / nominal["ismc"]["eci_total"])
        data["saving_percent"] = {"vs_paper_oismc": saving_paper, "vs_ismc": saving_ismc,
                                  "paper_reported_oismc_vs_ismc": 3.6}
        if args.samples:
            data["robustness"] = robustness_check(problem, result.x, args.samples, args.seed)
        print(f"weights: Q_o = {np.round(w[:2 * n], 4).tolist()}, R_o = {np.round(w[2 * n:3 * n], 5).tolist()}, "
              f"delta_o = {np.round(w[3 * n:], 4).tolist()}")
        for label in ("ismc", "oismc_paper", "oismc_tuned"):
            r = nominal[label]
            print(f"{label:12s} total ECI {r['eci_total']:10.2f}   MSE per case (link 1, link 2): "
                  + "  ".join(f"{c}: {m[0]:.3g}, {m[1]:.3g}" for c, m in zip(CASE_NAMES, r["mse"])))
        print(f"energy saved: {saving_paper:.1f} % against the paper's OISMC, {saving_ismc:.1f} % "
              f"against ISMC (the paper reports 3.6 % for its OISMC against ISMC)")
        if args.samples:
            rob = data["robustness"]
            for label in ("oismc_paper", "oismc_tuned"):
                print(f"{args.samples} perturbed plants, {label}: MSE within ISMC's on "
                      f"{100 * rob[label]['fraction_mse_within_ismc']:.0f} % of them, median energy saving "
                      f"against ISMC {rob[label]['median_eci_saving_vs_ismc_percent']:.1f} %")
    data["seconds"] = time.perf_counter() - start
    write_json(args.out / "tune.json", data)
    if not args.no_plots:
        from sim.plots import write_tune_figure

        print(f"figure: {args.out / write_tune_figure(args.out, data)}")
    print(f"results: {args.out / 'tune.json'} ({result.evaluations} evaluations, {data['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

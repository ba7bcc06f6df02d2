"""Tune OISMC's weights for least energy at ISMC's accuracy (``python -m sim.tune``), or
with ``--controller NAME`` any law's design at its own default accuracy
(:mod:`sim.studies.tuning.law_problem`).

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

from dataclasses import asdict

import numpy as np

from sim.controllers.design import lqr_gain
from sim.core.linearisation import operating_point_model
from sim.core.scenarios import cases_for
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.cases import needs_stream, study_cases
from sim.studies.common.perturbations import PerturbationSettings, draw_samples
from sim.studies.common.runs import design_controller, loop_timing
from sim.studies.tuning.costs import tracking_cost, tracking_costs
from sim.studies.tuning.result import TuningResult
from sim.studies.tuning.spec import TuningSpec

__all__ = ["run", "OISMCTuningProblem", "robustness_check", "law_robustness_check",
           "tracking_cost", "tracking_costs"]


class OISMCTuningProblem:
    """Energy of OISMC over the cases, and its MSE against ISMC's, for log10 weights.

    ``x = log10([diag Q_o (2n), diag R_o (n), delta_o (n)])``.
    """

    def __init__(self, model, reading, settings: SimulationSettings, cases=None,
                 hardware: HardwareProfile | None = None, scenarios: dict | None = None):
        self.model, self.settings, self.reading = model, settings, reading
        self.n = model.n
        if scenarios is None:
            scenarios = cases_for(model, sine_start=reading.sine_start)
        self.cases = [scenarios[c] for c in (list(scenarios) if cases is None else cases)]
        stream = needs_stream(self.cases)
        self.linear = operating_point_model(model, reading.linearisation)
        timing = loop_timing(settings, hardware)
        self.paper_oismc = design_controller("oismc", model, reading, timing)
        self.simulator = Simulator(model, self.paper_oismc, settings, runtime_gains=True,
                                   hardware=hardware, reference_stream=stream)
        self.ismc_simulator = Simulator(model, design_controller("ismc", model, reading, timing),
                                        settings, hardware=hardware, reference_stream=stream)
        mse, eci = tracking_cost(self.ismc_simulator, self.cases)
        self.ismc_mse, self.ismc_eci = mse[0], eci[0]
        st = self.paper_oismc.settings
        self.paper_x = np.log10(np.r_[np.full(2 * self.n, st.q_weight), np.full(self.n, st.r_weight),
                                      np.full(self.n, st.delta)])

    @property
    def bounds(self) -> list[tuple[float, float]]:
        """log10 ranges: Q_o in [1e-2, 1e6], R_o in [1e-4, 10], delta_o in [1e-2, 1e2]."""
        return [(-2.0, 6.0)] * (2 * self.n) + [(-4.0, 1.0)] * self.n + [(-2.0, 2.0)] * self.n

    def weights(self, x) -> dict:
        """``{"Q_o": diag (2n), "R_o": diag (n), "delta_o": (n)}`` for the log10 weights ``x``."""
        w = 10.0 ** np.asarray(x, dtype=float)
        n = self.n
        return {"Q_o": w[: 2 * n], "R_o": w[2 * n: 3 * n], "delta_o": w[3 * n:]}

    def gains(self, x) -> np.ndarray:
        """OISMC gain vector ``theta = [vec K_o, delta]`` for the log10 weights ``x``."""
        w = self.weights(x)
        K = lqr_gain(self.linear.A, self.linear.B, np.diag(w["Q_o"]), np.diag(w["R_o"]))
        return self.paper_oismc.with_gains(K_o=K, delta=w["delta_o"][:, None]).gain_vector()

    def evaluate(self, x):
        """``(sum of total ECI, MSE / MSE_ISMC - 1 per case and link)``."""
        return self.evaluate_many(np.atleast_2d(x))[0]

    def evaluate_many(self, X) -> list[tuple[float, np.ndarray]]:
        """:meth:`evaluate` for every row of ``X``, simulated as one batch."""
        m, e = tracking_costs(self.simulator, self.cases, [self.gains(x) for x in X])
        return [(float(e[j].sum()), (m[j, 0] / self.ismc_mse - 1.0).ravel())
                for j in range(len(X))]

    def report(self, x) -> dict:
        """MSE and ECI per case of ISMC, the paper's OISMC and OISMC at ``x``."""
        out = {}
        for label, theta in (("oismc_paper", self.gains(self.paper_x)), ("oismc_tuned", self.gains(x))):
            m, e = tracking_cost(self.simulator, self.cases, theta)
            out[label] = {"mse": m[0].tolist(), "eci": e[0].tolist(), "eci_total": float(e.sum())}
        out["ismc"] = {"mse": self.ismc_mse.tolist(), "eci": self.ismc_eci.tolist(),
                       "eci_total": float(self.ismc_eci.sum())}
        return out


def robustness_check(problem: OISMCTuningProblem, x, samples: int, seed: int,
                     percent: float = 20.0, payload: float = 1.0) -> dict:
    """Paper OISMC, tuned OISMC and ISMC on the same perturbed plants (masses and lengths
    within +-percent, tip payload 0..payload kg, drawn by
    :mod:`sim.studies.common.perturbations`, no disturbance or noise): medians, and how often
    each OISMC keeps MSE <= ISMC's on that plant (every case and link)."""
    plants = PerturbationSettings(**{**asdict(PerturbationSettings.none()), "percent": percent,
                                     "payload": payload})
    P = np.array([s.p for s in draw_samples(problem.model, plants, samples, seed)])
    results = {"samples": samples, "seed": seed, "percent": percent, "payload_kg": payload}
    m_ismc, e_ismc = tracking_cost(problem.ismc_simulator, problem.cases, plants=P)
    results["ismc"] = {"median_eci_total": float(np.median(e_ismc.sum(axis=(1, 2))))}
    for label, theta in (("oismc_paper", problem.gains(problem.paper_x)), ("oismc_tuned", problem.gains(x))):
        m, e = tracking_cost(problem.simulator, problem.cases, theta, plants=P)
        keeps = np.all(m <= m_ismc, axis=(1, 2))
        results[label] = {"median_eci_total": float(np.median(e.sum(axis=(1, 2)))),
                          "fraction_mse_within_ismc": float(keeps.mean()),
                          "median_eci_saving_vs_ismc_percent":
                              float(np.median(100 * (1 - e.sum(axis=(1, 2)) / e_ismc.sum(axis=(1, 2)))))}
    return results


def run(spec: TuningSpec, *, model=None, progress=None) -> TuningResult:
    """Tune OISMC's weights as :class:`TuningSpec` says (the problem of the module docstring),
    then check the best feasible point on ``spec.samples`` perturbed plants.

    ``model`` is the loaded ``spec.model`` (loaded here if None); ``progress(generation,
    total, best)`` is told each finished generation.
    """
    import time

    from sim.core.model import load_model
    from sim.studies.common.readings import resolve_reading
    from sim.studies.paper.claims import SAVING
    from sim.studies.tuning.optimiser import optimise

    start = time.perf_counter()
    model = load_model(spec.model) if model is None else model
    if spec.controller is not None:
        return _run_law(spec, model, progress, start)
    problem = OISMCTuningProblem(model, resolve_reading(spec.reading), spec.settings,
                                 hardware=spec.hardware, scenarios=_scenarios(spec, model))
    found = optimise(problem.evaluate, problem.bounds, seed=spec.seed, maxiter=spec.maxiter,
                     popsize=spec.popsize, progress=progress, x0=problem.paper_x,
                     evaluate_many=problem.evaluate_many)
    result = TuningResult(spec=spec, n=model.n, evaluations=found.evaluations,
                          history=found.history)
    if found.x is not None:
        result.weights = {k: v.tolist() for k, v in problem.weights(found.x).items()}
        result.gains = problem.gains(found.x).tolist()
        nominal = result.nominal = problem.report(found.x)
        tuned = nominal["oismc_tuned"]["eci_total"]
        result.saving_percent = {
            "vs_paper_oismc": 100 * (1 - tuned / nominal["oismc_paper"]["eci_total"]),
            "vs_ismc": 100 * (1 - tuned / nominal["ismc"]["eci_total"]),
            "paper_reported_oismc_vs_ismc": SAVING.value}
        if spec.samples:
            result.robustness = robustness_check(problem, found.x, spec.samples, spec.seed)
    result.seconds = time.perf_counter() - start
    return result


def _scenarios(spec: TuningSpec, model) -> dict | None:
    """The scenario file's cases, or None for the default ones."""
    if spec.scenario_file is None:
        return None
    return study_cases(model, scenario_file=spec.scenario_file, duration=spec.duration)


def _run_law(spec: TuningSpec, model, progress, start: float) -> TuningResult:
    """:func:`run` for ``spec.controller`` (:class:`~sim.studies.tuning.law_problem.LawTuningProblem`)."""
    import time

    from sim.studies.common.readings import resolve_reading
    from sim.studies.tuning.law_problem import LawTuningProblem
    from sim.studies.tuning.optimiser import optimise

    problem = LawTuningProblem(model, resolve_reading(spec.reading), spec.settings,
                               spec.controller, hardware=spec.hardware,
                               tolerance=spec.mse_tolerance, scenarios=_scenarios(spec, model))
    found = optimise(problem.evaluate, problem.bounds, seed=spec.seed, maxiter=spec.maxiter,
                     popsize=spec.popsize, progress=progress, x0=problem.paper_x,
                     evaluate_many=problem.evaluate_many)
    result = TuningResult(spec=spec, n=model.n, evaluations=found.evaluations,
                          history=found.history, search=dict(problem.fields))
    if found.x is not None:
        result.weights = problem.weights(found.x)
        result.gains = problem.gains(found.x).tolist()
        nominal = result.nominal = problem.report(found.x)
        default, tuned = (nominal[label]["eci_total"] for label in problem.labels())
        result.saving_percent = {"vs_default": 100 * (1 - tuned / default)}
        if spec.samples:
            result.robustness = law_robustness_check(problem, found.x, spec.samples, spec.seed)
    result.seconds = time.perf_counter() - start
    return result


def law_robustness_check(problem, x, samples: int, seed: int, percent: float = 20.0,
                         payload: float = 1.0) -> dict:
    """The default and the tuned design of a law on the same perturbed plants (as
    :func:`robustness_check`): medians, and how often the tuned design keeps its MSE summed
    over the joints within the default design's on that plant (every case)."""
    plants = PerturbationSettings(**{**asdict(PerturbationSettings.none()), "percent": percent,
                                     "payload": payload})
    P = np.array([s.p for s in draw_samples(problem.model, plants, samples, seed)])
    default_label, tuned_label = problem.labels()
    results = {"samples": samples, "seed": seed, "percent": percent, "payload_kg": payload}
    m0, e0 = tracking_cost(problem.simulator, problem.cases, problem.default.gain_vector(),
                           plants=P)
    m1, e1 = tracking_cost(problem.simulator, problem.cases, problem.gains(x), plants=P)
    results[default_label] = {"median_eci_total": float(np.median(e0.sum(axis=(1, 2))))}
    results[tuned_label] = {
        "median_eci_total": float(np.median(e1.sum(axis=(1, 2)))),
        "fraction_mse_within_default": float(np.all(m1.sum(axis=2) <= m0.sum(axis=2),
                                                    axis=1).mean()),
        "median_eci_saving_vs_default_percent":
            float(np.median(100 * (1 - e1.sum(axis=(1, 2)) / e0.sum(axis=(1, 2)))))}
    return results

"""Run the paper's study: every (case, controller) under one reading, with metrics.

Each controller is designed once on the nominal model, compiled once, and run
for all requested cases in one batch. A diverging run is reported with its
controller, case and time; the others are unaffected.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.controllers import registry
from sim.engine import SimulationSettings
from sim.linearisation import operating_point_model
from sim.metrics import eci, mse, step_characteristics
from sim.scenarios import Scenario, paper_cases
from sim.simulator import SimulationDiverged, Simulator, Trajectory, first_divergence
from sim.variants import Variant

__all__ = ["RunResult", "run_study", "design_controller", "gravity_reference_eci",
           "tracking_cost"]


@dataclass(frozen=True)
class RunResult:
    """One (case, controller, variant) run and its measures.

    Attributes
    ----------
    trajectory : Trajectory or None
        None when the run diverged.
    q_ref : ndarray (N+1, n) or None
        Reference angles at the sample times (rad).
    mse, eci : list of float
        Per link: rad^2 (eq. 33), N^2 m^2 s (eq. 34).
    step : dict
        ``{"link1": StepCharacteristics.as_dict(), ...}`` for the links with a step.
    error : str or None
        The divergence message, if the run diverged.
    """

    case: str
    controller: str
    variant: str
    backend: str
    trajectory: Trajectory | None
    q_ref: np.ndarray | None
    mse: list | None
    eci: list | None
    step: dict | None
    error: str | None = None

    @property
    def eci_total(self) -> float | None:
        return None if self.eci is None else float(sum(self.eci))


def design_controller(name: str, model, variant: Variant, **overrides):
    """Design ``name`` on ``model`` under ``variant`` (settings and linear model);
    ``overrides`` replace settings fields on top of the variant's."""
    spec = registry()[name]
    settings = spec.settings(**{**variant.settings_for(name), **overrides})
    linear = operating_point_model(model, variant.linearisation)
    return spec.design(settings, model, linear)


def _measure(scenario: Scenario, traj: Trajectory, dt: float):
    q_ref = scenario.reference_angles(traj.t)
    e = q_ref - traj.q
    step = {}
    for i in scenario.step_links:
        ref = scenario.references[i]
        step[f"link{i + 1}"] = step_characteristics(
            traj.t, traj.q[:, i], target=ref.offset, y0=scenario.q0[i]).as_dict()
    return q_ref, mse(e).tolist(), eci(traj.u, dt).tolist(), step


def run_study(model, cases: list[str], controllers: list[str], variant: Variant,
              settings: SimulationSettings, *, backend: str = "auto") -> list[RunResult]:
    """All requested runs, in the order controllers x cases."""
    scenarios = paper_cases(model.n, sine_start=variant.sine_start)
    chosen = [scenarios[c] for c in cases]
    results = []
    for name in controllers:
        sim = Simulator(model, design_controller(name, model, variant), settings, backend=backend)
        engine = "vm" if sim.backend == "vm" else "compiled"  # a cache hit is still compiled
        trajectories = sim.simulate_batch([s.x0 for s in chosen],
                                          [s.reference_vector() for s in chosen])
        for scenario, traj in zip(chosen, trajectories):
            when = first_divergence(traj, settings.divergence_bound)
            if when is not None:
                error = str(SimulationDiverged(name, scenario.name, when, settings.divergence_bound))
                results.append(RunResult(scenario.name, name, variant.name, engine,
                                         None, None, None, None, None, error))
                continue
            q_ref, m, e, step = _measure(scenario, traj, settings.dt)
            results.append(RunResult(scenario.name, name, variant.name, engine,
                                     traj, q_ref, m, e, step))
    return results


def gravity_reference_eci(model, scenario: Scenario, settings: SimulationSettings) -> list[float]:
    """``int_0^T G(q_r(t))^2 dt`` per joint (N^2 m^2 s): the energy of the torque that
    holds the arm on its reference against gravity alone.

    Not a strict lower bound for every trajectory (dynamic torques can cancel part
    of G while moving), but every controller that tracks the reference closely
    must deliver about this much.
    """
    t = np.arange(settings.steps) * settings.dt
    q_ref = scenario.reference_angles(t)
    G = np.asarray(model.functions["G"].map(t.size)(q_ref.T, model.p))
    return eci(G.T, settings.dt).tolist()


def tracking_cost(scenario: Scenario, traj: Trajectory, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Per link MSE (rad^2) and ECI (N^2 m^2 s) of one run; inf for a non-finite run."""
    if not np.isfinite(traj.x).all():
        return np.full(traj.n, np.inf), np.full(traj.n, np.inf)
    return mse(scenario.reference_angles(traj.t) - traj.q), eci(traj.u, dt)

"""Tune any law's design for least energy at its own default accuracy (``armctl tune
--controller NAME``).

For a law whose registry entry declares tunable design parameters (``SPEC.tunable``: the
settings fields and the range of the factor each may be scaled by), the problem is

    minimise   sum over cases of ECI_total(law(s_0 * 10^x))
    subject to sum_i MSE_i(law(s_0 * 10^x), case) <= (1 + tol) sum_i MSE_i(law(s_0), case)
               for every case,

the MSE summed over the joints ``i``, with the tolerance ``tol`` (5 % by default). Per joint
the condition would be dominated by the joints that barely move: a joint holding still at an
MSE of 1e-8 rad^2 whose chattering doubles it would veto a design that halves the energy (on
UR5, ISMC's switching gain could not be lowered at all). Over
``x`` (one log10 factor per tunable field, ``x = 0`` the default design ``s_0``: the
paper's settings on its arm, the per-arm design on any other, for the loop's timing). A field
that holds a value per joint (a per-arm switching gain) is scaled as a whole. Every candidate
is designed again (an LQR-type law solves its Riccati equation for the candidate's weights) and
runs as runtime gains of one compiled loop, so no candidate compiles anything; a candidate
whose design fails, or whose gains do not have the default design's shape, is infeasible.
"""
from __future__ import annotations

import numpy as np

from sim.controllers import registry
from sim.core.scenarios import cases_for
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.cases import needs_stream
from sim.studies.common.runs import (
    controller_settings,
    design_controller,
    loop_timing,
    per_arm,
)
from sim.studies.tuning.costs import tracking_cost, tracking_costs

__all__ = ["LawTuningProblem", "tunable_fields"]


def tunable_fields(name: str, settings) -> dict[str, tuple[float, float]]:
    """``{field: (low, high)}``: the log10 range of the factor each tunable field of law
    ``name`` may be scaled by, for these settings (``{}`` if the law declares none)."""
    spec = registry()[name]
    return dict(spec.tunable(settings)) if spec.tunable is not None else {}


class LawTuningProblem:
    """Energy of law ``controller`` over the cases, and its MSE against its default design's,
    for log10 factors ``x`` of its tunable fields (module docstring)."""

    def __init__(self, model, reading, settings: SimulationSettings, controller: str,
                 cases=None, hardware: HardwareProfile | None = None, tolerance: float = 0.05,
                 scenarios: dict | None = None):
        self.model, self.settings, self.reading, self.name = model, settings, reading, controller
        self.tolerance = tolerance
        self.n = model.n
        if scenarios is None:
            scenarios = cases_for(model, sine_start=reading.sine_start)
        self.cases = [scenarios[c] for c in (cases or list(scenarios))]
        self.timing = loop_timing(settings, hardware)
        self.default_settings = controller_settings(controller, reading,
                                                    model if per_arm(model, reading) else None,
                                                    self.timing)
        self.fields = tunable_fields(controller, self.default_settings)
        if not self.fields:
            raise ValueError(f"controller {controller!r} declares no tunable design parameters")
        self.default = design_controller(controller, model, reading, self.timing)
        self.simulator = Simulator(model, self.default, settings, runtime_gains=True,
                                   hardware=hardware, reference_stream=needs_stream(self.cases))
        self.paper_x = np.zeros(len(self.fields))
        mse, eci = tracking_cost(self.simulator, self.cases)
        self.default_mse, self.default_eci = mse[0], eci[0]

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return list(self.fields.values())

    def weights(self, x) -> dict:
        """The tuned settings fields ``{field: value}`` (a number, or a list per joint)."""
        out = {}
        for (name, _), factor in zip(self.fields.items(), 10.0 ** np.asarray(x, dtype=float)):
            value = getattr(self.default_settings, name)
            out[name] = ([float(v) * factor for v in value] if isinstance(value, tuple)
                         else float(value) * factor)
        return out

    def _overrides(self, x) -> dict:
        return {k: tuple(v) if isinstance(v, list) else v for k, v in self.weights(x).items()}

    def gains(self, x) -> np.ndarray | None:
        """The law's gain vector for the factors ``x``, or None if that design fails or its
        gains do not fit the compiled loop."""
        try:
            ctl = design_controller(self.name, self.model, self.reading, self.timing,
                                    **self._overrides(x))
        except (ValueError, np.linalg.LinAlgError, ArithmeticError):
            return None
        theta = ctl.gain_vector()
        if theta.shape != self.default.gain_vector().shape or not np.all(np.isfinite(theta)):
            return None
        return theta

    def evaluate(self, x):
        return self.evaluate_many(np.atleast_2d(x))[0]

    def evaluate_many(self, X) -> list[tuple[float, np.ndarray]]:
        """``(sum of total ECI, sum_i MSE / ((1 + tol) sum_i MSE_default) - 1 per case)`` for
        every row."""
        thetas = [self.gains(x) for x in X]
        ok = [t for t in thetas if t is not None]
        infeasible = (np.inf, np.full(len(self.cases), np.inf))
        if not ok:
            return [infeasible] * len(X)
        m, e = tracking_costs(self.simulator, self.cases, ok)
        results, j = [], 0
        for theta in thetas:
            if theta is None:
                results.append(infeasible)
                continue
            bound = (1.0 + self.tolerance) * self.default_mse.sum(axis=1)
            results.append((float(e[j].sum()), m[j, 0].sum(axis=1) / bound - 1.0))
            j += 1
        return results

    def labels(self) -> tuple[str, str]:
        return f"{self.name}_default", f"{self.name}_tuned"

    def report(self, x) -> dict:
        """MSE and ECI per case of the default and the tuned design."""
        out = {}
        for label, theta in zip(self.labels(), (self.default.gain_vector(), self.gains(x))):
            m, e = tracking_cost(self.simulator, self.cases, theta)
            out[label] = {"mse": m[0].tolist(), "eci": e[0].tolist(), "eci_total": float(e.sum())}
        return out

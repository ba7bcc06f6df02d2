"""What every study does with a law: design it under a reading, and keep a run's result.

:func:`design_controller` designs a registered law on a model under a reading of the paper
(its settings overridden as the reading says); :class:`RunResult` is one run with its
labels and measures (a diverging run keeps its status: controller, case and time are in
:attr:`RunResult.error`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.controllers import registry
from sim.controllers.arm_design import LoopTiming
from sim.core.linearisation import operating_point_model
from sim.core.metrics import RunMetrics
from sim.core.scenarios import design_pose
from sim.core.trajectory import Trajectory
from sim.engine.hardware import HardwareProfile
from sim.engine.settings import SimulationSettings
from sim.studies.common.readings import Reading, resolve_reading

__all__ = ["RunResult", "design_controller", "controller_settings", "per_arm", "loop_timing"]


@dataclass(frozen=True)
class RunResult:
    """One (case, controller, reading) run and its measures.

    Attributes
    ----------
    backend : {"compiled", "vm"}
        What ran the horizon.
    trajectory : Trajectory
        The run, with its status.
    q_ref : ndarray (N+1, n)
        Reference angles at the sample times (rad).
    metrics : RunMetrics
        Its measures (None when the run diverged).
    """

    case: str
    controller: str
    reading: str
    backend: str
    trajectory: Trajectory
    q_ref: np.ndarray
    metrics: RunMetrics

    @property
    def completed(self) -> bool:
        return self.metrics.completed

    @property
    def error(self) -> str | None:
        """The divergence message, e.g. ``"oismc diverged in case II at t = ... s (...)"``."""
        return None if self.completed else self.metrics.status.message(self.controller, self.case)

    @property
    def mse(self) -> list | None:
        """Per link MSE (rad^2, eq. 33)."""
        return self.metrics.record()["mse"]

    @property
    def eci(self) -> list | None:
        """Per link ECI (N^2 m^2 s, eq. 34)."""
        return self.metrics.record()["eci"]

    @property
    def eci_total(self) -> float | None:
        return self.metrics.record()["eci_total"]

    @property
    def step(self) -> dict | None:
        """``{"link1": StepCharacteristics.as_dict(), ...}`` for the links with a step."""
        return self.metrics.record()["step"]


def loop_timing(settings: SimulationSettings | None = None,
                hardware: HardwareProfile | None = None) -> LoopTiming:
    """When the law acts in a run with these settings (default: the study's) and this
    hardware profile (default: the ideal loop): a sampled law every control period (the
    profile's ``period``, else every step), its torque ``delay`` periods late plus the rate
    filter's time constant ``1 / (2 pi f_c)``; the continuous law every step ``dt``, at once."""
    settings = SimulationSettings() if settings is None else settings
    if hardware is None or not hardware.sampled:
        return LoopTiming(period=settings.dt)
    period = hardware.period if hardware.period is not None else settings.dt
    lag = hardware.delay * period
    if hardware.rate_filter_hz:
        lag += 1.0 / (2 * math.pi * hardware.rate_filter_hz)
    return LoopTiming(period=period, lag=lag, sampled=True)


def design_controller(name: str, model, reading: Reading | None = None,
                      timing: LoopTiming | None = None, feedforward: str = "as-designed",
                      **overrides):
    """Design controller ``name`` on ``model`` under a reading of the paper (default: the
    paper as written, ``resolve_reading("paper")``), for a law that acts with ``timing``
    (default: :func:`loop_timing` of the study's settings in the ideal loop), with the
    nominal-model ``feedforward`` it lacks added
    (:func:`sim.controllers.model_terms.with_feedforward`; default none).

    The settings are the registered dataclass's defaults (the paper's values), then, on an
    arm other than the paper's (:attr:`sim.core.model.Model.is_paper_arm`) unless the
    reading's ``design`` is ``"paper"``, the law's per-arm design (``SPEC.arm_design``), then
    the reading's overrides, then ``overrides``; the linear model is the reading's
    linearisation at ``x = 0`` for the paper's designs and at the arm's design pose
    (:func:`sim.controllers.arm_design.design_pose`) for the per-arm ones.

    Examples
    --------
    >>> from sim.core.model import load_model
    >>> from sim.studies.common.readings import resolve_reading
    >>> model = load_model("arm2")
    >>> lqrt = design_controller("lqrt", model, resolve_reading("paper"))
    >>> lqrt.gains["K"].shape          # u = -K [x; x_e], eq. (22)
    (2, 6)
    >>> design_controller("ismc", model, resolve_reading("paper"), delta=8.0).settings.delta
    8.0
    >>> design_controller("ismc", model).settings == design_controller(
    ...     "ismc", model, resolve_reading("paper")).settings
    True
    """
    reading = resolve_reading("paper") if reading is None else reading
    arm = per_arm(model, reading)
    settings = controller_settings(name, reading, model if arm else None, timing, **overrides)
    q = design_pose(model) if arm else None
    linear = operating_point_model(model, reading.linearisation, q=q)
    designed = registry()[name].design(settings, model, linear)
    if feedforward == "as-designed":
        return designed
    from sim.controllers.model_terms import with_feedforward

    return with_feedforward(designed, feedforward, model)


def per_arm(model, reading: Reading) -> bool:
    """Whether the laws take their per-arm designs on ``model`` under ``reading``."""
    return reading.design == "auto" and not model.is_paper_arm


def controller_settings(name: str, reading: Reading, model=None,
                        timing: LoopTiming | None = None, **overrides):
    """The settings dataclass of controller ``name`` under ``reading``: its defaults (the
    paper's values), then its per-arm design for ``model`` and ``timing`` (if a model is
    given; default timing :func:`loop_timing`), then the reading's overrides, then
    ``overrides``."""
    spec = registry()[name]
    timing = loop_timing() if timing is None else timing
    arm = spec.arm_design(model, timing) if model is not None and spec.arm_design else {}
    return spec.settings(**{**arm, **reading.settings_for(name), **overrides})



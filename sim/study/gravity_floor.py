"""The energy that gravity alone demands along a reference: a floor under every ECI.

``int_0^T G(q_r(t))^2 dt`` per joint, summed over the control instants like the ECI of a
held torque (``sum_k G(q_r(t_k))^2 dt``, k = 0..N-1), in a compiled loop
(:class:`~sim.engine.backends.reduction.Reduction`).
"""
from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from sim.engine.backends.reduction import Reduction
from sim.engine.graph import reference_sample
from sim.engine.layout import REFERENCE
from sim.engine.settings import SimulationSettings
from sim.scenarios import Scenario

__all__ = ["gravity_reference_eci", "gravity_reference_eci_at"]



@lru_cache(maxsize=8)
def _floor_loop(model_functions_G: ca.Function, n: int, n_p: int, dt: float) -> Reduction:
    z, r, p = ca.SX.sym("z", 1 + n), ca.SX.sym("r", REFERENCE.size(n)), ca.SX.sym("p", n_p)
    k, acc = z[0], z[1:]
    G = model_functions_G(reference_sample(r, k * dt, n).q, p)
    step = ca.Function("floor", [z, r, p], [ca.vertcat(k + 1, acc + G * G)], ["z", "r", "p"],
                       ["z_next"])
    return Reduction(step, "gravity_floor")


def gravity_reference_eci(model, scenario: Scenario, settings: SimulationSettings) -> list[float]:
    """``int_0^T G(q_r(t))^2 dt`` per joint (N^2 m^2 s): the energy of the torque that
    holds the arm on its reference against gravity alone.

    Not a strict lower bound for every trajectory (dynamic torques can cancel part
    of G while moving), but every controller that tracks the reference closely
    must deliver about this much.
    """
    return gravity_reference_eci_at(model, scenario, settings.dt, [settings.duration])[0]


def gravity_reference_eci_at(model, scenario: Scenario, dt: float, horizons) -> list[list[float]]:
    """:func:`gravity_reference_eci` for each of ``horizons`` (s, whole multiples of ``dt``),
    in one pass of the compiled loop along the longest: ``sum_k G(q_r(t_k))^2 dt`` over the
    ``T / dt`` held samples ``t_k = k dt``, as :func:`sim.metrics.eci` sums a held torque."""
    ends = [int(round(h / dt)) for h in horizons]
    loop = _floor_loop(model.functions["G"], model.n, model.p.size, dt)
    constants = {"r": scenario.reference_vector(), "p": model.p}
    z, done, at = np.zeros(1 + model.n), 0, {}
    for end in sorted(set(ends)):
        z = loop.run(z, constants, end - done)
        done, at[end] = end, (z[1:] * dt).tolist()
    return [at[end] for end in ends]

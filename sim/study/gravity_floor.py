"""The energy that gravity alone demands along a reference: a floor under every ECI."""
from __future__ import annotations

import numpy as np

from sim.engine.settings import SimulationSettings
from sim.metrics import eci
from sim.scenarios import Scenario

__all__ = ["gravity_reference_eci", "gravity_reference_eci_at"]

_CHUNK = 10_000  # samples per call of the mapped G: one small map, reused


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
    from one evaluation of G along the longest: ``sum_k G(q_r(t_k))^2 dt`` over the
    ``T / dt`` held samples ``t_k = k dt``, as :func:`sim.metrics.eci` sums a held torque."""
    ends = [int(round(h / dt)) for h in horizons]
    t = np.arange(max(ends)) * dt
    q_ref = scenario.reference_angles(t).T
    G = np.empty(q_ref.shape)  # C order, as CasADi returns it: the same sums as before
    size = min(_CHUNK, t.size)
    mapped = model.functions["G"].map(size)
    for start in range(0, t.size, size):
        block = q_ref[:, start: start + size]
        fun = mapped if block.shape[1] == size else model.functions["G"].map(block.shape[1])
        G[:, start: start + block.shape[1]] = np.asarray(fun(block, model.p))
    return [eci(G[:, :end].T, dt).tolist() for end in ends]

"""What gravity alone demands along a reference: a floor under every ECI and every drive.

Along the reference ``q_r(t)``, summed and maximised over the control instants
``t_k = k dt`` (k = 0..N-1, the instants at which a held torque is applied), per joint:

    ECI_G = sum_k G(q_r(t_k))^2 dt           (N^2 m^2 s; the energy of holding the reference)
    tau_G = max_k |G(q_r(t_k))|              (N m; the torque that holds it anywhere along it)

both in one compiled loop (:class:`~sim.engine.backends.reduction.Reduction`).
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

__all__ = ["gravity_reference_eci", "gravity_reference_eci_at", "gravity_holding_torque"]


@lru_cache(maxsize=8)
def _floor_loop(model_functions_G: ca.Function, n: int, n_p: int, dt: float) -> Reduction:
    """``z = [k, sum G^2 (n), max |G| (n)]`` advanced by one control instant."""
    z, r, p = ca.SX.sym("z", 1 + 2 * n), ca.SX.sym("r", REFERENCE.size(n)), ca.SX.sym("p", n_p)
    k, energy, peak = z[0], z[1: 1 + n], z[1 + n:]
    G = model_functions_G(reference_sample(r, k * dt, n).q, p)
    step = ca.Function("floor", [z, r, p], [ca.vertcat(k + 1, energy + G * G,
                                                       ca.fmax(peak, ca.fabs(G)))],
                       ["z", "r", "p"], ["z_next"])
    return Reduction(step, "gravity_floor")


def _along_reference(model, scenario: Scenario, dt: float, ends) -> list[np.ndarray]:
    """The loop's ``z`` along ``scenario``'s reference after each of ``ends`` steps (one pass)."""
    loop = _floor_loop(model.functions["G"], model.n, model.p.size, dt)
    constants = {"r": scenario.reference_vector(), "p": model.p}
    z, done, at = np.zeros(1 + 2 * model.n), 0, {}
    for end in sorted(set(ends)):
        z = loop.run(z, constants, end - done)
        done, at[end] = end, z
    return [at[end] for end in ends]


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
    in one pass of the compiled loop along the longest."""
    ends = [int(round(h / dt)) for h in horizons]
    return [(z[1: 1 + model.n] * dt).tolist() for z in _along_reference(model, scenario, dt, ends)]


def gravity_holding_torque(model, scenario: Scenario, settings: SimulationSettings) -> list[float]:
    """``max_k |G(q_r(t_k))|`` per joint (N m): the smallest torque limit under which the
    drive can hold the arm still at every point of the reference.

    A drive limited below it cannot track the reference even quasi-statically; tracking
    (acceleration, the controllers' corrections) needs more on top.
    """
    return _along_reference(model, scenario, settings.dt, [settings.steps])[0][1 + model.n:].tolist()

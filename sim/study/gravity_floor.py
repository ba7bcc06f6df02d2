"""The energy that gravity alone demands along a reference: a floor under every ECI."""
from __future__ import annotations

import numpy as np

from sim.engine.settings import SimulationSettings
from sim.metrics import eci
from sim.scenarios import Scenario

__all__ = ["gravity_reference_eci"]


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

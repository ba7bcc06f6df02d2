"""Shared fixtures: loaded models and seeded random states."""
from __future__ import annotations

import numpy as np
import pytest

from sim.core.model import load_model

SEEDS = [0, 1, 2, 3, 4]


@pytest.fixture(scope="session", params=["arm2", "arm3", "arm2_hanging", "arm2_upright"])
def model(request):
    """Each generated model at its default parameters (q1 from the horizontal, or from the
    hanging or upright vertical)."""
    return load_model(request.param)


@pytest.fixture(scope="session")
def arm2():
    return load_model("arm2")


def random_state(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q in [-pi, pi] rad, dq in [-3, 3] rad/s, u in [-20, 20] N m."""
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n), rng.uniform(-20, 20, n)


def appendix_i_numpy(q, dq, p):
    """M, V, G of the paper's Appendix I in plain NumPy (an independent reference)."""
    m1, m2, l1, l2, _, g = p
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M = np.array([[m1 * l1**2 / 3 + m2 * l1**2 + m2 * l2**2 / 3 + m2 * l1 * l2 * c2,
                   m2 * l2**2 / 3 + m2 * l1 * l2 * c2 / 2],
                  [m2 * l2**2 / 3 + m2 * l1 * l2 * c2 / 2, m2 * l2**2 / 3]])
    V = np.array([-m2 * l1 * l2 * s2 * (dq[0] * dq[1] + dq[1] ** 2 / 2),
                  m2 * l1 * l2 * s2 * dq[0] ** 2 / 2])
    G = np.array([(m1 / 2 + m2) * g * l1 * np.cos(q[0]) + m2 * g * l2 * np.cos(q[0] + q[1]) / 2,
                  m2 * g * l2 * np.cos(q[0] + q[1]) / 2])
    return M, V, G


def evaluate_law(controller, x, xi, q_r, dq_r, ddq_r):
    """Numeric output, integrand and initial state of a controller at one point."""
    import casadi as ca

    from sim.controllers.base import ReferenceSample

    n = len(q_r)
    xs, xis = ca.SX.sym("x", 2 * n), ca.SX.sym("xi", controller.n_states)
    ref = ReferenceSample(ca.DM(q_r), ca.DM(dq_r), ca.DM(ddq_r))
    u = controller.output(xs, xis, ref)
    fun = ca.Function("law", [xs, xis], [u, controller.integrand(xs, xis, ref, u),
                                         controller.initial_state(xs, ref)])
    return [np.asarray(v).ravel() for v in fun(x, xi)]

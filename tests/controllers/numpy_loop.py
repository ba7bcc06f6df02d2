"""An independent closed loop in plain NumPy: Appendix I's arm, RK4 and a zero-order hold.

Nothing here calls CasADi or the generated model: the plant is
``ddq = M^-1 (u - V - G)`` with :func:`tests.conftest.appendix_i_numpy`, and the law is
given as NumPy functions. At ``t_k = k dt`` the torque ``u_k = law(x_k, xi_k, ref(t_k))`` is
held over the step while RK4 integrates ``[x; xi]`` with ``dxi/dt = rate(x, xi, ref(t))``,
as :mod:`sim.engine.graph` states the loop.
"""
from __future__ import annotations

import numpy as np

from tests.conftest import appendix_i_numpy


def reference(scenario, t: float):
    """``(q_r, dq_r, ddq_r)`` of a :class:`sim.core.scenarios.Scenario` at time ``t``."""
    refs = scenario.references
    arg = np.array([r.omega * t + r.phase for r in refs])
    a = np.array([r.amplitude for r in refs])
    w = np.array([r.omega for r in refs])
    c = np.array([r.offset for r in refs])
    return c + a * np.sin(arg), a * w * np.cos(arg), -a * w * w * np.sin(arg)


def closed_loop(p, law, rate, x0, xi0, scenario, dt: float, steps: int):
    """``(x, xi)`` at the ``steps + 1`` samples; ``law(x, xi, ref)`` (N m) and
    ``rate(x, xi, ref)`` take ``ref = (q_r, dq_r, ddq_r)``."""
    n = len(x0) // 2

    def plant(x, u):
        M, V, G = appendix_i_numpy(x[:n], x[n:], p)
        return np.concatenate([x[n:], np.linalg.solve(M, u - V - G)])

    x, xi = np.array(x0, dtype=float), np.array(xi0, dtype=float)
    xs, xis = [x], [xi]
    for k in range(steps):
        t = k * dt
        u = law(x, xi, reference(scenario, t))

        def rhs(tau, z):
            zx, zxi = z[: 2 * n], z[2 * n:]
            return np.concatenate([plant(zx, u), rate(zx, zxi, reference(scenario, t + tau))])

        z = np.concatenate([x, xi])
        k1 = rhs(0.0, z)
        k2 = rhs(dt / 2, z + dt / 2 * k1)
        k3 = rhs(dt / 2, z + dt / 2 * k2)
        k4 = rhs(dt, z + dt * k3)
        z = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x, xi = z[: 2 * n], z[2 * n:]
        xs.append(x)
        xis.append(xi)
    return np.array(xs), np.array(xis)

"""Plain NumPy baseline: a Python loop over the steps of the held-input RK4.

The closed loop of :class:`bench.baselines.laws.ClosedLoop` is stepped exactly
as the engine steps it (``u_k`` from ``x_k`` and ``ref(t_k)``, held; one RK4
step with the reference at ``t_k``, ``t_k + dt/2``, ``t_k + dt``), with the
same operation order, so the result can match the engine bit for bit.
"""
from __future__ import annotations

import numpy as np

from bench.baselines.laws import ClosedLoop, Law, reference

__all__ = ["simulate_numpy"]


def simulate_numpy(law: Law, x0, r, p, dt: float, steps: int):
    """Simulate ``steps`` steps of length ``dt``.

    Parameters
    ----------
    law : Law
    x0 : array_like (4,)
    r : array_like (8,)
        References ``[c, a, w, phi]`` per link.
    p : array_like (6,)
        Plant parameters.
    dt : float
        Step (s).
    steps : int
        Number of steps ``N``.

    Returns
    -------
    x : ndarray (N+1, 4)
    u : ndarray (N, 2)
    xi : ndarray (N+1, n_xi)
    """
    loop = ClosedLoop(law, r, p)
    z = loop.initial_state(x0)
    zs = np.empty((steps + 1, loop.nz))
    u_out = np.empty((steps, 2))
    zs[0] = z
    h, h6 = dt / 2, dt / 6
    for k in range(steps):
        t = dt * k
        ref0, ref_h, ref1 = reference(loop.r, t), reference(loop.r, t + h), reference(loop.r, t + dt)
        u = loop.output(z, ref0)
        k1 = loop.derivative(z, u, ref0)
        k2 = loop.derivative(z + h * k1, u, ref_h)
        k3 = loop.derivative(z + h * k2, u, ref_h)
        k4 = loop.derivative(z + dt * k3, u, ref1)
        z = z + h6 * (((k1 + 2 * k2) + 2 * k3) + k4)
        zs[k + 1] = z
        u_out[k] = u
    return zs[:, :4], u_out, zs[:, 4:]

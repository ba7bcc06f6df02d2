"""SciPy baseline: ``solve_ivp`` (RK45) over each control interval with the torque held.

At every sample ``t_k`` the controller output ``u_k`` is computed from the
state, then ``solve_ivp`` integrates ``[f(x, u_k, p); integrand]`` from ``t_k``
to ``t_{k+1}`` (adaptive Dormand-Prince 5(4), ``max_step = dt``) and its end
state starts the next interval. This is a different integrator from the
engine's fixed-step RK4, so it agrees only to the integrators' truncation and
tolerance level (and less once a ``sign(s)`` term switches differently).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from bench.baselines.laws import ClosedLoop, Law, reference

__all__ = ["simulate_scipy", "SOLVER_OPTIONS"]

#: Options passed to ``solve_ivp`` besides ``max_step = dt`` (SciPy's defaults).
SOLVER_OPTIONS = {"method": "RK45", "rtol": 1e-3, "atol": 1e-6}


def simulate_scipy(law: Law, x0, r, p, dt: float, steps: int):
    """Simulate ``steps`` control intervals of length ``dt``.

    Returns
    -------
    x : ndarray (N+1, 4)
    u : ndarray (N, 2)
    nfev : int
        Right-hand-side evaluations over all intervals.
    """
    loop = ClosedLoop(law, r, p)
    z = loop.initial_state(x0)
    x = np.empty((steps + 1, 4))
    u_out = np.empty((steps, 2))
    x[0] = z[:4]
    nfev = 0
    for k in range(steps):
        t0, t1 = dt * k, dt * (k + 1)
        u = loop.output(z, reference(loop.r, t0))

        def rhs(t, w, u=u):
            return loop.derivative(w, u, reference(loop.r, t))

        sol = solve_ivp(rhs, (t0, t1), z, max_step=dt, **SOLVER_OPTIONS)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at t = {t0:.6f} s: {sol.message}")
        z = sol.y[:, -1]
        nfev += sol.nfev
        x[k + 1] = z[:4]
        u_out[k] = u
    return x, u_out, nfev

"""python-control baseline: ``control.nlsys`` and ``input_output_response``, torque held.

The plant and the controller's integrator states form one nonlinear system
``dz/dt = [f(x, u, p); integrand(z, ref(t))]`` with input ``u``. python-control
cannot simulate a sampled controller in a continuous loop, so the loop over
samples is ours: at each ``t_k`` the controller output ``u_k`` is computed and
``input_output_response`` simulates ``[t_k, t_{k+1}]`` with that constant input
(RK45, ``max_step = dt``; python-control integrates with ``solve_ivp``).
"""
from __future__ import annotations

import control
import numpy as np

from bench.baselines.laws import ClosedLoop, Law, reference

__all__ = ["simulate_python_control", "SOLVER_OPTIONS"]

#: Integrator options given to ``input_output_response`` besides ``max_step = dt``.
SOLVER_OPTIONS = {"solve_ivp_method": "RK45"}


def closed_loop_system(loop: ClosedLoop) -> control.NonlinearIOSystem:
    """The plant with the controller's states as a ``control.nlsys`` with input ``u``."""
    def update(t, z, u, params):
        return loop.derivative(z, u, reference(loop.r, t))

    return control.nlsys(update, None, inputs=2, states=loop.nz, name="arm2_zoh")


def simulate_python_control(law: Law, x0, r, p, dt: float, steps: int):
    """Simulate ``steps`` control intervals of length ``dt``.

    Returns
    -------
    x : ndarray (N+1, 4)
    u : ndarray (N, 2)
    """
    loop = ClosedLoop(law, r, p)
    system = closed_loop_system(loop)
    z = loop.initial_state(x0)
    x = np.empty((steps + 1, 4))
    u_out = np.empty((steps, 2))
    x[0] = z[:4]
    for k in range(steps):
        t0, t1 = dt * k, dt * (k + 1)
        u = loop.output(z, reference(loop.r, t0))
        response = control.input_output_response(
            system, timepts=np.array([t0, t1]), inputs=np.column_stack([u, u]),
            initial_state=z, solve_ivp_kwargs={"max_step": dt}, **SOLVER_OPTIONS)
        z = np.asarray(response.states)[:, -1]
        x[k + 1] = z[:4]
        u_out[k] = u
    return x, u_out

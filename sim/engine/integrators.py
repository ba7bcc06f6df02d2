"""The one fixed-step integrator of the project: classic Runge-Kutta 4 with held input."""
from __future__ import annotations

__all__ = ["rk4_step"]


def rk4_step(rhs, z, w, dt):
    """One RK4 step of ``dz/dt = rhs(t, z, w)`` from ``(t, z)`` with ``w`` held.

    ``z_next = z + dt/6 (k1 + 2 k2 + 2 k3 + k4)`` with the usual stages. Works on
    CasADi symbols and on NumPy arrays alike; ``rhs`` takes ``(tau, z, w)`` where
    ``tau`` is the time offset inside the step (0, dt/2 or dt), which callers use
    to evaluate references at the stage times.

    Parameters
    ----------
    rhs : callable
        ``rhs(tau, z, w) -> dz`` with ``tau`` the offset from the step's start (s).
    z : array_like
        State at the start of the step.
    w : array_like
        Input held constant over the step (zero-order hold).
    dt : float
        Step length (s).
    """
    k1 = rhs(0.0, z, w)
    k2 = rhs(dt / 2, z + dt / 2 * k1, w)
    k3 = rhs(dt / 2, z + dt / 2 * k2, w)
    k4 = rhs(dt, z + dt * k3, w)
    return z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

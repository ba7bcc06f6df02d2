"""Design helpers shared by the laws: integral augmentation, LQR gains, switching."""
from __future__ import annotations

from importlib.metadata import version

import casadi as ca
import numpy as np

from sim.core.linearisation import LinearModel
from sim.core.user_cache import remembered

__all__ = ["augment_with_integrator", "lqr_gain", "switching"]


def augment_with_integrator(linear: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """``A~ = [[A, 0], [-C, 0]]``, ``B~ = [[B], [-D]]`` for ``dx_e/dt = r - C x`` (eq. 20)."""
    n_x, n_y = linear.A.shape[0], linear.C.shape[0]
    A_aug = np.block([[linear.A, np.zeros((n_x, n_y))], [-linear.C, np.zeros((n_y, n_y))]])
    B_aug = np.vstack([linear.B, -linear.D])
    return A_aug, B_aug


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """State-feedback gain ``K = R^-1 B^T P`` of ``u = -K x`` with ``P`` from the CARE
    ``A^T P + P A - P B R^-1 B^T P + Q = 0`` (eqs. 21, 28), via ``control.lqr``.

    python-control (with the SciPy and matplotlib it imports, seconds on this machine) is
    loaded only when a gain is designed for the first time: the gain is remembered in the
    user's cache under ``(A, B, Q, R)`` and python-control's version
    (:func:`sim.core.user_cache.remembered`), like a compiled loop.
    """
    arrays = [np.ascontiguousarray(m, dtype=float) for m in (A, B, Q, R)]

    def design():
        import control

        K, _, _ = control.lqr(*arrays)
        return np.asarray(K, dtype=float)

    return remembered("lqr", [*arrays, version("control")], design)


def switching(s, phi=None):
    """``sign(s)``, or ``sat(s / phi)`` for a boundary layer ``phi`` (elementwise; ``phi``
    a number or a CasADi column, None for no boundary layer)."""
    if phi is None:
        return ca.sign(s)
    return ca.fmin(ca.fmax(s / phi, -1.0), 1.0)

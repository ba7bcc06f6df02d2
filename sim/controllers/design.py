"""Design helpers shared by the laws: integral augmentation, LQR gains, switching."""
from __future__ import annotations

from importlib.metadata import version

import casadi as ca
import numpy as np

from sim.core.checks import check_nonnegative
from sim.core.linearisation import LinearModel
from sim.core.user_cache import remembered

__all__ = ["augment_with_integrator", "lqr_gain", "zero_order_hold", "switching",
           "check_boundary_layer"]


def augment_with_integrator(linear: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """``A~ = [[A, 0], [-C, 0]]``, ``B~ = [[B], [-D]]`` for ``dx_e/dt = r - C x`` (eq. 20)."""
    n_x, n_y = linear.A.shape[0], linear.C.shape[0]
    A_aug = np.block([[linear.A, np.zeros((n_x, n_y))], [-linear.C, np.zeros((n_y, n_y))]])
    B_aug = np.vstack([linear.B, -linear.D])
    return A_aug, B_aug


def lqr_gain(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
             period: float = 0.0) -> np.ndarray:
    """State-feedback gain ``K = R^-1 B^T P`` of ``u = -K x`` with ``P`` from the CARE
    ``A^T P + P A - P B R^-1 B^T P + Q = 0`` (eqs. 21, 28), via ``control.lqr``.

    With a ``period`` ``T > 0``, the gain of the law sampled every ``T`` with its torque held
    (zero-order hold) instead: on ``x_(k+1) = A_d x_k + B_d u_k`` with
    ``[[A_d, B_d], [0, I]] = expm([[A, B], [0, 0]] T)``, the DARE's gain
    ``K = (R T + B_d^T P B_d)^-1 B_d^T P A_d`` for the weights ``Q T`` and ``R T``
    (``control.dlqr``; the weights scaled by ``T`` so that the cost approximates the
    continuous one and the gain tends to the CARE's as ``T -> 0``).

    python-control (with the SciPy and matplotlib it imports, seconds on this machine) is
    loaded only when a gain is designed for the first time: the gain is remembered in the
    user's cache under ``(A, B, Q, R)`` and python-control's version
    (:func:`sim.core.user_cache.remembered`), like a compiled loop.
    """
    arrays = [np.ascontiguousarray(m, dtype=float) for m in (A, B, Q, R)]

    def design():
        import control

        if period <= 0:
            K, _, _ = control.lqr(*arrays)
            return np.asarray(K, dtype=float)
        A_d, B_d = zero_order_hold(arrays[0], arrays[1], period)
        K, _, _ = control.dlqr(A_d, B_d, arrays[2] * period, arrays[3] * period)
        return np.asarray(K, dtype=float)

    key = [*arrays, version("control")] + ([np.array([period])] if period > 0 else [])
    return remembered("lqr", key, design)


def zero_order_hold(A: np.ndarray, B: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """``(A_d, B_d)`` of ``dx/dt = A x + B u`` with ``u`` held over ``period``:
    ``[[A_d, B_d], [0, I]] = expm([[A, B], [0, 0]] period)`` (SciPy's ``expm``)."""
    from scipy.linalg import expm

    n_x, n_u = B.shape
    block = np.zeros((n_x + n_u, n_x + n_u))
    block[:n_x, :n_x], block[:n_x, n_x:] = A, B
    E = expm(block * period)
    return E[:n_x, :n_x], E[:n_x, n_x:]


def switching(s, phi=None):
    """``sign(s)``, or ``sat(s / phi)`` for a boundary layer ``phi`` (elementwise; ``phi``
    a number or a CasADi column, None for no boundary layer)."""
    if phi is None:
        return ca.sign(s)
    return ca.fmin(ca.fmax(s / phi, -1.0), 1.0)


def check_boundary_layer(owner: str, layer) -> None:
    """Raise ValueError unless ``layer`` (a settings' ``boundary_layer``: one value for every
    joint or a tuple of one per joint) is finite and >= 0, and either every joint has a layer
    (> 0) or none has."""
    layers = layer if isinstance(layer, tuple) else (layer,)
    check_nonnegative(owner, **{f"boundary_layer[{i}]" if len(layers) > 1 else "boundary_layer": b
                                for i, b in enumerate(layers)})
    if len(set(layers)) > 1 and 0 in layers:
        raise ValueError(f"{owner}.boundary_layer: either every joint has a layer or none has, "
                         f"got {layers}")

"""LQR with integral action, LQRT (paper eqs. 19-22).

On the linear model (7)-(8), augmented with ``x_e = int_0^t (r - C x) dt``,

    d/dt [x; x_e] = [[A, 0], [-C, 0]] [x; x_e] + [[B], [-D]] u + [[0], [I]] r   (eq. 20)
    u = -K [x; x_e],   K = R^-1 B~^T P,  P from the Riccati equation (21)   (eq. 22)

with ``Q = I6`` and ``R = 0.01 I2`` (eq. 31). As printed, the feedback acts on
the state ``x`` itself, not on ``x - x_r``, and there is no gravity feedforward:
the integral states alone carry the load, which is why LQRT is slow.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from sim.controllers.base import ControllerSpec, ReferenceSample
from sim.controllers.design import augment_with_integrator, lqr_gain
from sim.controllers.gains import GainsMixin
from sim.core.checks import check_positive
from sim.core.linearisation import LinearModel

__all__ = ["LQRTSettings", "LQRT", "design_lqrt", "SPEC"]


@dataclass(frozen=True)
class LQRTSettings:
    """LQRT weights ``Q = q_weight I_{3n}``, ``R = r_weight I_n`` (eq. 31)."""

    q_weight: float = 1.0
    r_weight: float = 0.01

    def __post_init__(self):
        check_positive("LQRTSettings", q_weight=self.q_weight, r_weight=self.r_weight)


class LQRT(GainsMixin):
    """LQRT law ``u = -K_x x - K_e x_e``; state ``xi = x_e`` (rad s); gain ``K = [K_x | K_e]`` (n, 3n)."""

    name = "lqrt"

    def __init__(self, gain: np.ndarray, n: int):
        self.gains = {"K": np.asarray(gain, dtype=float)}
        self.n = n
        self.n_states = n

    def initial_state(self, x0, ref0: ReferenceSample):
        return ca.DM.zeros(self.n)

    def output(self, x, xi, ref: ReferenceSample):
        return -ca.mtimes(self.gain("K"), ca.vertcat(x, xi))

    def integrand(self, x, xi, ref: ReferenceSample, u):
        return ref.q - x[: self.n]


def design_lqrt(settings: LQRTSettings, model, linear: LinearModel) -> LQRT:
    """Gain from ``control.lqr`` on the augmented model (eqs. 20-22)."""
    A_aug, B_aug = augment_with_integrator(linear)
    Q = settings.q_weight * np.eye(A_aug.shape[0])
    R = settings.r_weight * np.eye(linear.n)
    return LQRT(lqr_gain(A_aug, B_aug, Q, R), linear.n)


SPEC = ControllerSpec(name="lqrt", title="LQRT", settings=LQRTSettings, design=design_lqrt,
                      color="tab:green", order=2, paper=True)

"""Exciting trajectories: a periodic finite Fourier series per joint within the joint limits,
designed for the smallest condition number of the stacked base regressor.

Joint ``j`` follows, with base frequency ``w_f = 2 pi f`` and ``H`` harmonics (Swevers,
Ganseman, Tukel, de Schutter and Van Brussel, 1997),

    q_j(t)   = c_j + s sum_k ( a_jk / (k w_f) sin(k w_f t) - b_jk / (k w_f) cos(k w_f t) ),
    dq_j(t)  = s sum_k ( a_jk cos(k w_f t) + b_jk sin(k w_f t) ),
    ddq_j(t) = s sum_k k w_f ( -a_jk sin(k w_f t) + b_jk cos(k w_f t) ),

periodic with period ``1 / f``, so it can be repeated and averaged. The last harmonic's
coefficients are set so that every period starts and ends at rest,
``sum_k a_jk = 0`` (``dq = 0``) and ``sum_k k b_jk = 0`` (``ddq = 0``), so that a robot
can be brought to ``q(0)`` and started there. For any coefficients
``a, b`` the scale ``s`` and the offsets ``c`` are the largest and the centred ones that
keep every joint within ``(1 - margin)`` of its position range (about its middle), of its
velocity limit and of its acceleration limit, checked on a grid of ``check_rate`` Hz over
a period (while the coefficients are searched, on 40 instants per period of the highest
harmonic, which the margin covers; the result is scaled on the fine grid). The coefficients
minimise ``log cond(W_b)``, ``W_b`` the base regressor stacked
at ``samples`` instants of a period: the best of ``candidates`` seeded random coefficient
sets, refined by L-BFGS-B (finite differences) for at most ``iterations`` iterations. The
first random candidate, scaled to the same limits, is the reference it is compared to.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

__all__ = ["ExcitationSettings", "FourierTrajectory", "Excitation", "design_excitation",
           "limits_of"]


@dataclass(frozen=True)
class ExcitationSettings:
    """The design's settings (module docstring); ``acceleration`` (rad/s^2, or m/s^2) is the
    limit of joints whose model states none, like ``velocity`` (rad/s) and ``position``
    (rad, +-) for joints without those limits."""

    harmonics: int = 5
    frequency: float = 0.1
    margin: float = 0.05
    acceleration: float = 10.0
    velocity: float = 2.0
    position: float = math.pi
    samples: int = 100
    candidates: int = 20
    iterations: int = 20
    check_rate: float = 1000.0
    seed: int = 21

    def __post_init__(self):
        if not (isinstance(self.harmonics, int) and 1 <= self.harmonics <= 20):
            raise ValueError(f"ExcitationSettings: harmonics = {self.harmonics!r} must be 1..20")
        for name in ("frequency", "acceleration", "velocity", "position", "check_rate"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"ExcitationSettings: {name} = {value!r} must be > 0")
        if not 0 <= self.margin < 1:
            raise ValueError(f"ExcitationSettings: margin = {self.margin!r} must be in [0, 1)")
        for name in ("samples", "candidates"):
            if getattr(self, name) < 1:
                raise ValueError(f"ExcitationSettings: {name} must be >= 1")
        if self.iterations < 0:
            raise ValueError("ExcitationSettings: iterations must be >= 0")

    @property
    def period(self) -> float:
        return 1.0 / self.frequency


@dataclass(frozen=True)
class FourierTrajectory:
    """``q, dq, ddq`` of the module docstring; ``a, b`` (n, H) already scaled by ``s``."""

    frequency: float
    offset: np.ndarray
    a: np.ndarray
    b: np.ndarray

    def __call__(self, t):
        """``q, dq, ddq`` at times ``t`` (N,), each (N, n)."""
        t = np.asarray(t, dtype=float)[:, None]
        w = 2 * np.pi * self.frequency
        k = np.arange(1, self.a.shape[1] + 1)
        arg = w * k[None, :] * t                       # (N, H)
        sin, cos = np.sin(arg), np.cos(arg)
        q = self.offset + (sin @ (self.a / (w * k)).T - cos @ (self.b / (w * k)).T)
        dq = cos @ self.a.T + sin @ self.b.T
        ddq = (-sin @ (self.a * w * k).T + cos @ (self.b * w * k).T)
        return q, dq, ddq

    def record(self) -> dict:
        return {"frequency": self.frequency, "offset": self.offset.tolist(),
                "a": self.a.tolist(), "b": self.b.tolist()}


def limits_of(model, settings: ExcitationSettings):
    """``(lower, upper, velocity, acceleration)`` per joint: the model's, else the settings'."""
    lim = model.limits
    lower = np.where(np.isfinite(lim.lower), lim.lower, -settings.position)
    upper = np.where(np.isfinite(lim.upper), lim.upper, settings.position)
    velocity = np.where(np.isfinite(lim.velocity), lim.velocity, settings.velocity)
    acceleration = np.full(model.n, settings.acceleration)
    return lower, upper, velocity, acceleration


@dataclass(frozen=True)
class Excitation:
    """The designed trajectory, its condition number, and the random reference's."""

    trajectory: FourierTrajectory
    condition: float
    random_condition: float
    random_trajectory: FourierTrajectory
    settings: ExcitationSettings
    limits: tuple


def _scaled(coefficients, settings, limits, grid) -> FourierTrajectory:
    n = limits[0].size
    a, b = np.split(coefficients.reshape(n, 2 * settings.harmonics), 2, axis=1)
    k = np.arange(1, settings.harmonics + 1)
    a, b = a.copy(), b.copy()
    a[:, -1] = -a[:, :-1].sum(axis=1)                      # dq(0) = 0
    b[:, -1] = -(b[:, :-1] * k[:-1]).sum(axis=1) / k[-1]   # ddq(0) = 0
    unit = FourierTrajectory(settings.frequency, np.zeros(n), a, b)
    q, dq, ddq = unit(grid)
    lower, upper, velocity, acceleration = limits
    keep = 1 - settings.margin
    spread = (q.max(axis=0) - q.min(axis=0)) / 2
    ratios = np.concatenate([keep * (upper - lower) / 2 / np.maximum(spread, 1e-300),
                             keep * velocity / np.maximum(np.abs(dq).max(axis=0), 1e-300),
                             keep * acceleration / np.maximum(np.abs(ddq).max(axis=0), 1e-300)])
    s = float(ratios.min())
    offset = (lower + upper) / 2 - s * (q.max(axis=0) + q.min(axis=0)) / 2
    return FourierTrajectory(settings.frequency, offset, s * a, s * b)


def design_excitation(regressor, base, settings: ExcitationSettings = ExcitationSettings(),
                      ) -> Excitation:
    """The trajectory of the module docstring for a model's ``regressor`` and ``base``."""
    model = regressor.model
    limits = limits_of(model, settings)
    grid = np.arange(0.0, settings.period, 1.0 / settings.check_rate)
    coarse = np.arange(40 * settings.harmonics) * settings.period / (40 * settings.harmonics)
    design = np.arange(settings.samples) * settings.period / settings.samples
    columns = base.independent

    def log_cond(x) -> float:
        traj = _scaled(x, settings, limits, coarse)
        W = regressor.stacked(*traj(design), columns=columns)
        eig = np.linalg.eigvalsh(W.T @ W)  # squares of the singular values, a 10th the time
        return float(np.log(eig[-1] / eig[0]) / 2) if eig[0] > 0 else 1e3

    rng = np.random.default_rng(settings.seed)
    size = model.n * 2 * settings.harmonics
    starts = [rng.uniform(-1, 1, size) for _ in range(settings.candidates)]
    scores = [log_cond(x) for x in starts]
    best = starts[int(np.argmin(scores))]
    if settings.iterations:
        result = scipy.optimize.minimize(log_cond, best, method="L-BFGS-B",
                                         options={"maxiter": settings.iterations})
        if result.fun < min(scores):
            best = result.x
    trajectory = _scaled(best, settings, limits, grid)
    reference = _scaled(starts[0], settings, limits, grid)
    return Excitation(trajectory=trajectory, condition=float(np.exp(log_cond(best))),
                      random_condition=float(np.exp(scores[0])), random_trajectory=reference,
                      settings=settings, limits=limits)

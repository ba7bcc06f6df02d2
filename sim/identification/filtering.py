"""Zero-phase filtering of an experiment: rates and accelerations from its positions, and
the parallel filtering and decimation of the regressor and the efforts.

1. Positions ``q`` (and given rates and accelerations) pass through a Butterworth low-pass
   filter forwards and backwards (SciPy's ``butter`` and ``filtfilt``: order 4 each way,
   no phase lag), cut-off ``cutoff`` Hz; missing rates and accelerations are central
   differences of the filtered positions (``numpy.gradient``); rates below
   :data:`STILL` are 0.
2. **Parallel filtering**: the regressor ``Y(q, dq, ddq)`` at every sample and the measured
   efforts pass through the *same* zero-phase filter. The filter is linear, so
   ``filt(tau) = filt(Y) pi`` holds exactly, even across the steps of Coulomb friction's
   ``sign(dq)``, where filtering only the efforts would leave a smeared step no regressor
   row can match.
3. **Decimation**: the first and last ``edge`` samples (two periods of the cut-off), where
   the filter's start-up transient lives, are dropped, and every ``k``-th sample kept,
   ``k = floor(fs / (2 cutoff))`` (at least 1): the filtered signals hold nothing above
   the cut-off, so the kept rate ``2 cutoff`` loses nothing a fit can use, and the kept
   residuals are close to independent, as the standard deviations assume.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

#: Rates below this (rad/s or m/s) are the filter's rounding of a joint that does not move,
#: and are taken as 0, so that Coulomb friction's ``sign(dq)`` is 0 there too.
STILL = 1e-9

__all__ = ["STILL", "FilterSettings", "Samples", "prepare", "parallel", "edge_samples",
           "minimum_samples"]


@dataclass(frozen=True)
class FilterSettings:
    """``cutoff`` (Hz) of the Butterworth filter of ``order``; ``decimate`` False keeps
    every sample after the edges."""

    cutoff: float = 10.0
    order: int = 4
    decimate: bool = True

    def __post_init__(self):
        if not (np.isfinite(self.cutoff) and self.cutoff > 0):
            raise ValueError(f"FilterSettings: cutoff = {self.cutoff!r} Hz must be > 0")
        if not (isinstance(self.order, int) and 1 <= self.order <= 8):
            raise ValueError(f"FilterSettings: order = {self.order!r} must be 1..8")


@dataclass(frozen=True)
class Samples:
    """One experiment's samples at its own rate: ``t`` (N,), filtered ``q`` and the rates
    ``dq``, ``ddq`` from them, and the measured efforts ``tau`` (N, n), unfiltered; ``keep``
    selects the samples a fit uses (edges dropped, decimated)."""

    source: str
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray
    edge: int
    step: int
    b: np.ndarray
    a: np.ndarray

    @property
    def inner(self) -> slice:
        return slice(self.edge, self.t.size - self.edge)

    @property
    def keep(self) -> slice:
        return slice(self.edge, self.t.size - self.edge, self.step)

    def low(self, x: np.ndarray) -> np.ndarray:
        """``x`` (along its first axis) through the zero-phase filter."""
        return scipy.signal.filtfilt(self.b, self.a, x, axis=0)


def edge_samples(rate: float, cutoff: float) -> int:
    """Samples dropped at each end: two periods of the cut-off."""
    return int(np.ceil(2 * rate / cutoff))


def minimum_samples(rate: float, cutoff: float) -> int:
    """The fewest samples an experiment needs: both edges and one more period."""
    return 3 * edge_samples(rate, cutoff) + 1


def prepare(experiment, settings: FilterSettings) -> Samples:
    """Steps 1 and the choice of samples of step 3 (module docstring); a ValueError names
    the file if the cut-off is not below Nyquist."""
    rate = 1.0 / experiment.dt
    if settings.cutoff >= rate / 2:
        raise ValueError(f"{experiment.source}: --cutoff {settings.cutoff:g} Hz is not below "
                         f"half the sampling rate ({rate / 2:g} Hz)")
    b, a = scipy.signal.butter(settings.order, settings.cutoff / (rate / 2))

    def low(x):
        return scipy.signal.filtfilt(b, a, x, axis=0)

    t = experiment.t
    q = low(experiment.q)
    dq = low(experiment.dq) if experiment.dq is not None else np.gradient(q, t, axis=0)
    ddq = low(experiment.ddq) if experiment.ddq is not None else np.gradient(dq, t, axis=0)
    dq = np.where(np.abs(dq) < STILL, 0.0, dq)  # a still joint's rounding: sign(dq) = 0
    edge = edge_samples(rate, settings.cutoff)
    step = max(1, int(rate // (2 * settings.cutoff))) if settings.decimate else 1
    return Samples(source=experiment.source, t=t, q=q, dq=dq, ddq=ddq, tau=experiment.tau,
                   edge=edge, step=step, b=b, a=a)


def parallel(regressor, samples: Samples, columns) -> tuple[np.ndarray, np.ndarray]:
    """Step 2 and 3: the filtered, decimated stacked regressor ``W`` (joint-major, only
    ``columns``) and efforts ``y`` of ``samples``."""
    Y = regressor.samples(samples.q, samples.dq, samples.ddq)[:, :, columns]
    Y = samples.low(Y)[samples.keep]
    tau = samples.low(samples.tau)[samples.keep]
    return Y.transpose(1, 0, 2).reshape(-1, Y.shape[2]), tau.T.ravel()

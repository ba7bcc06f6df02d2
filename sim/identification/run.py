"""Identify a model from experiments: data checked, filtered, fitted three ways, validated.

``identify(model, experiments, settings)`` is the whole estimation of ``armctl identify``:
the base parameters of the model's regressor (:mod:`~sim.identification.base`), every
experiment filtered and decimated (:mod:`~sim.identification.filtering`) and stacked,
checked for rank, then OLS and WLS (:mod:`~sim.identification.least_squares`) and the
physically consistent SDP (:mod:`~sim.identification.consistent`) with the WLS weights.
``predict`` gives the errors of any standard parameters on held-out experiments.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim.identification.base import base_parameters
from sim.identification.consistent import (
    ConsistencySettings,
    closest_standard,
    consistent_fit,
)
from sim.identification.data import DataError
from sim.identification.filtering import (
    FilterSettings,
    minimum_samples,
    parallel,
    prepare,
)
from sim.identification.least_squares import least_squares

__all__ = ["IdentifySettings", "Identification", "identify", "predict", "check_experiment",
           "stacked", "RANK_TOLERANCE"]

#: A direction of the base parameters whose singular value is below this fraction of the
#: largest is one the data cannot see (a rank-deficient experiment).
RANK_TOLERANCE = 1e-9


@dataclass(frozen=True)
class IdentifySettings:
    """The filter, the consistent fit's settings, and the seed of the base parameters'
    random states."""

    filter: FilterSettings = field(default_factory=FilterSettings)
    consistency: ConsistencySettings = field(default_factory=ConsistencySettings)
    seed: int = 21


@dataclass(frozen=True)
class Identification:
    """Everything one identification found; ``report`` and ``model_folder`` read it."""

    model: object
    regressor: object
    base: object
    experiments: list
    samples: int
    ols: object
    wls: object
    consistent: object
    ls_standard: np.ndarray
    fit_rms: dict
    settings: IdentifySettings


def check_experiment(experiment, settings: FilterSettings) -> None:
    """Refuse an experiment the filter cannot take: a cut-off at or above half its sampling
    rate, or fewer samples than both edges and one period of the cut-off."""
    rate = 1.0 / experiment.dt
    if settings.cutoff >= rate / 2:
        raise DataError(f"{experiment.source}: sampled at {rate:g} Hz; the cut-off "
                        f"{settings.cutoff:g} Hz must be below half of it (--cutoff)")
    need = minimum_samples(rate, settings.cutoff)
    if experiment.samples < need:
        raise DataError(f"{experiment.source}: {experiment.samples} samples; the "
                        f"{settings.cutoff:g} Hz filter needs at least {need} at {rate:g} Hz "
                        "(two periods of the cut-off at each end, and one to fit)")


def _unseen(Wb: np.ndarray, base) -> list[str]:
    """The base parameters (by their leading standard parameter) in the directions the data
    do not excite; empty when the stacked regressor has full rank."""
    _, s, Vt = np.linalg.svd(Wb, full_matrices=False)
    weak = s < RANK_TOLERANCE * s[0]
    names = []
    for v in Vt[weak]:
        for k in np.flatnonzero(np.abs(v) > 0.1):
            name = base.names[base.independent[k]]
            if name not in names:
                names.append(name)
    return names


def stacked(regressor, base, experiments, filter_settings):
    """``W_b``, ``y`` of all experiments (joint-major within each, experiments appended
    joint by joint so the per-joint blocks stay contiguous), and the filtered samples."""
    blocks, ys, prepared = [], [], []
    for experiment in experiments:
        samples = prepare(experiment, filter_settings)
        W, y = parallel(regressor, samples, base.independent)
        blocks.append(W.reshape(regressor.n, -1, W.shape[1]))
        ys.append(y.reshape(regressor.n, -1))
        prepared.append(samples)
    W = np.concatenate(blocks, axis=1).reshape(-1, blocks[0].shape[2])
    return W, np.concatenate(ys, axis=1).ravel(), prepared


def identify(model, regressor, experiments, settings: IdentifySettings = IdentifySettings()
             ) -> Identification:
    """The module docstring's estimation; a :class:`DataError` names the files when the
    data are too few or cannot see some base parameters."""
    base = base_parameters(regressor, seed=settings.seed)
    files = ", ".join(e.source for e in experiments)
    W, y, _ = stacked(regressor, base, experiments, settings.filter)
    n, r = regressor.n, base.rank
    if W.shape[0] // n <= r:
        raise DataError(f"{files}: {W.shape[0] // n} samples after filtering and decimation "
                        f"({settings.filter.cutoff:g} Hz cut-off); more than {r} (the base "
                        "parameters) are needed: record longer")
    unseen = _unseen(W, base)
    if unseen:
        raise DataError(f"{files}: rank-deficient experiment: the data cannot see "
                        f"{', '.join(unseen)} (combinations in the base parameters); excite "
                        "every joint (armctl excite)")
    ols = least_squares(W, y, n, weighted=False)
    wls = least_squares(W, y, n, weighted=True)
    fit = consistent_fit(W, y, wls.weights, base, regressor.nominal, n, settings.consistency)
    ls_standard = closest_standard(base, wls.beta, regressor.nominal)
    rms = {}
    for name, beta in (("urdf", base.of(regressor.nominal)), ("wls", wls.beta),
                       ("consistent", base.of(fit.pi))):
        rms[name] = np.sqrt(((y - W @ beta).reshape(n, -1) ** 2).mean(axis=1))
    return Identification(model=model, regressor=regressor, base=base, experiments=experiments,
                          samples=W.shape[0] // n, ols=ols, wls=wls, consistent=fit,
                          ls_standard=ls_standard, fit_rms=rms, settings=settings)


def predict(regressor, experiment, pis: dict, filter_settings: FilterSettings) -> dict:
    """For each named standard parameter vector of ``pis``: the predicted efforts and the
    RMS and largest error per joint against the measured efforts of ``experiment`` (away
    from the filter's edges; the states filtered, the efforts as measured)."""
    samples = prepare(experiment, filter_settings)
    k = samples.inner
    Y = regressor.samples(samples.q[k], samples.dq[k], samples.ddq[k])
    measured = samples.tau[k]
    out = {"t": samples.t[k], "measured": measured}
    for name, pi in pis.items():
        tau = Y @ np.asarray(pi, dtype=float)
        err = tau - measured
        out[name] = {"tau": tau, "rms": np.sqrt((err ** 2).mean(axis=0)),
                     "max": np.abs(err).max(axis=0)}
    noise = measured - samples.low(samples.tau)[k]
    out["noise_floor"] = np.sqrt((noise ** 2).mean(axis=0))
    return out


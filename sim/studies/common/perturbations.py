"""Seeded perturbations of a nominal run: plant parameters, torque disturbances, noise.

Sample ``k`` of a study with seed ``S`` draws everything from
``numpy.random.default_rng(SeedSequence(S, spawn_key=(k,)))`` (the k-th child of
``SeedSequence(S).spawn``), so a sample depends on nothing but ``S`` and ``k``: not on how
many samples there are, nor on how they are split among threads or machines, and every
controller and case sees the same plant and the same disturbance for the same k (paired
samples):

- masses and lengths scaled by ``U(1 - P/100, 1 + P/100)`` each, tip payload ``U(0, M)`` kg;
- per joint a step torque ``U(-a, a)`` N m switched on at ``U(T/10, 9 T/10)`` s for a run
  of ``T`` s (``U(1, 9)`` s for the default 10 s), and a
  sinusoid of amplitude ``U(0, b)`` N m at ``U(0.5, 5)`` rad/s;
- per joint band-limited torque noise: white Gaussian noise through a first-order
  low-pass of cutoff ``f_c`` Hz (exact discretisation), scaled to an RMS of ``c`` N m;
- measurement noise on q and dq, Gaussian with ``sigma_q`` (rad) and ``sigma_dq``
  (rad/s), a fresh sample every control step.

The noise of a sample is a :class:`NoiseStream`, drawn chunk by chunk so that no run holds
its whole record.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from sim.core.checks import check_nonnegative
from sim.engine.layout import DISTURBANCE, exogenous_layout

__all__ = ["PerturbationSettings", "Sample", "draw_sample", "draw_samples", "NoiseStream",
           "noise_record", "SCALED_KINDS"]

#: Parameter kinds scaled by ``U(1 - P/100, 1 + P/100)`` (a URDF arm's per-body mass scales too).
SCALED_KINDS = ("mass", "length", "mass_scale")


@dataclass(frozen=True)
class PerturbationSettings:
    """Ranges of the perturbations (see module docstring); all zero is the nominal run."""

    percent: float = 20.0
    payload: float = 1.0
    step_torque: float = 2.0
    sine_torque: float = 1.0
    noise_torque: float = 0.5
    noise_cutoff_hz: float = 5.0
    sigma_q: float = 1e-3
    sigma_dq: float = 1e-2

    def __post_init__(self):
        check_nonnegative("PerturbationSettings", **asdict(self))
        if self.percent >= 100:
            raise ValueError(f"percent = {self.percent!r} must be < 100 (masses and lengths stay > 0)")
        if self.noise_cutoff_hz <= 0:
            raise ValueError(f"noise_cutoff_hz = {self.noise_cutoff_hz!r} must be > 0")

    @classmethod
    def none(cls) -> "PerturbationSettings":
        """No perturbation at all: every sample is the nominal run."""
        return cls(percent=0, payload=0, step_torque=0, sine_torque=0, noise_torque=0,
                   sigma_q=0, sigma_dq=0)


@dataclass(frozen=True)
class Sample:
    """One draw: plant parameters ``p``, disturbance ``d`` (:data:`DISTURBANCE` per joint,
    4n) and the seed of its noise record."""

    index: int
    p: list
    d: list
    noise_seed: int

    def as_dict(self) -> dict:
        return asdict(self)


def draw_sample(model, settings: PerturbationSettings, seed: int, index: int,
                duration: float = 10.0) -> Sample:
    """Sample ``index`` of the study seeded ``seed`` (see module docstring), drawn from
    ``SeedSequence(seed, spawn_key=(index,))`` alone: the ``index``-th child of
    ``SeedSequence(seed).spawn``, without drawing the others (any chunk of a study can be
    rebuilt on its own, in any process).

    Which entries of ``p`` are scaled, and which one is the payload, comes from the
    model's parameter kinds (``"mass"``, ``"length"``; ``"payload"``), not their names.
    ``duration`` (s) is the run's: the step torques switch on within its middle 80 %.
    """
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    p = model.p.copy()
    for j, kind in enumerate(model.parameter_kinds):
        if kind in SCALED_KINDS:
            p[j] *= rng.uniform(1 - settings.percent / 100, 1 + settings.percent / 100)
    for j, kind in enumerate(model.parameter_kinds):
        if kind == "payload":
            p[j] = rng.uniform(0.0, settings.payload)
    joints = [{"step": rng.uniform(-settings.step_torque, settings.step_torque),
               "t_on": rng.uniform(duration / 10, 9 * duration / 10),
               "sine": rng.uniform(0.0, settings.sine_torque),
               "omega": rng.uniform(0.5, 5.0)} for _ in range(model.n)]
    return Sample(index=index, p=p.tolist(), d=DISTURBANCE.pack(joints).tolist(),
                  noise_seed=int(rng.integers(2**63)))


def draw_samples(model, settings: PerturbationSettings, count: int, seed: int,
                 duration: float = 10.0) -> list[Sample]:
    """Samples ``0 .. count - 1`` (:func:`draw_sample`), for studies small enough to hold."""
    return [draw_sample(model, settings, seed, k, duration) for k in range(count)]


class NoiseStream:
    """The exogenous input ``w`` of one sample (:func:`~sim.engine.layout.exogenous_layout`),
    drawn chunk by chunk: ``stream(start, count)`` returns the next ``count`` rows, and the
    rows do not depend on how the horizon is cut into chunks (calls must come in order).

    Measurement noise is white Gaussian, ``sigma_q`` and ``sigma_dq`` per step; the torque
    noise is white Gaussian through ``y_k = a y_{k-1} + sqrt(1 - a^2) x_k``,
    ``a = exp(-2 pi f_c dt)``, scaled to ``noise_torque`` RMS and started stationary.
    """

    def __init__(self, settings: PerturbationSettings, noise_seed: int, n: int, dt: float):
        white, start = np.random.SeedSequence(noise_seed).spawn(2)
        self._rng = np.random.default_rng(white)
        self._settings, self._n, self._next = settings, n, 0
        self._blocks = exogenous_layout(n)
        self._a = math.exp(-2 * math.pi * settings.noise_cutoff_hz * dt)
        self._state = self._a * np.random.default_rng(start).standard_normal(n)  # lfilter's zi

    def __call__(self, start: int, count: int) -> np.ndarray:
        from scipy.signal import lfilter

        if start != self._next:
            raise ValueError(f"noise rows are drawn in order: expected start {self._next}, "
                             f"got {start}")
        st, blocks = self._settings, self._blocks
        # one draw for every block; float32 halves the cost of drawing
        w = self._rng.standard_normal((count, blocks.size), dtype=np.float32).astype(float)
        w[:, blocks.slice("noise_q")] *= st.sigma_q
        w[:, blocks.slice("noise_dq")] *= st.sigma_dq
        torque = blocks.slice("torque")
        a = self._a
        y, zf = lfilter([math.sqrt(1 - a * a)], [1.0, -a], w[:, torque], axis=0,
                        zi=self._state[None, :])
        self._state = zf[0]
        w[:, torque] = st.noise_torque * y
        self._next = start + count
        return w


def noise_record(settings: PerturbationSettings, noise_seed: int, steps: int, n: int,
                 dt: float) -> np.ndarray:
    """The whole (steps, 3n) record of :class:`NoiseStream` at once (for short runs and tests)."""
    return NoiseStream(settings, noise_seed, n, dt)(0, steps)

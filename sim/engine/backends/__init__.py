"""What runs the closed loop: C compiled from the step's instructions, or CasADi's VM.

- :mod:`~sim.engine.backends.codegen`: C for an SX function, scalar or in SIMD lanes;
- :mod:`~sim.engine.backends.driver`: the loops around the step (one run, or W in lanes);
- :mod:`~sim.engine.backends.cache`: compile once, cache on disk, load back;
- :mod:`~sim.engine.backends.compiled`, :mod:`~sim.engine.backends.vm`: the two backends;
- :mod:`~sim.engine.backends.lanes`: W runs at once in SIMD lanes (exact or vector math);
- :mod:`~sim.engine.backends.reduction`: a compiled loop ``z <- f(z, ...)`` with no
  recording (the gravity floor).

Every backend takes the carried state ``z`` (:func:`~sim.engine.layout.sample_layout`),
advances it by up to ``steps`` steps, writes every ``save_every``-th sample and torque into
the caller's arrays (those given), stops after the step at which the run diverges, and
returns ``(z_end, steps_taken)``; their results are the same to the last bit (tested).
"""
from __future__ import annotations

__all__ = ["saved_counts"]


def saved_counts(first: int, steps: int, save_every: int) -> tuple[int, int]:
    """``(samples, torques)`` a chunk records: samples ``k + 1`` and torques ``k`` that are
    multiples of ``save_every``, for the global steps ``k = first .. first + steps - 1``."""
    def multiples(lo: int, hi: int) -> int:  # multiples of save_every in [lo, hi)
        return -(-hi // save_every) - -(-lo // save_every)
    return multiples(first + 1, first + steps + 1), multiples(first, first + steps)

"""The robustness study's samples: sample ``k`` drawn from its index alone, on a model loaded
once per process (workers rebuild both from the spec)."""
from __future__ import annotations

from functools import lru_cache

from sim.core.model import load_model
from sim.studies.common.perturbations import Sample, draw_sample
from sim.studies.robustness.spec import RobustnessSpec

__all__ = ["cached_model", "sample_of"]


@lru_cache(maxsize=8)
def cached_model(name: str):
    return load_model(name)


def sample_of(spec: RobustnessSpec, index: int) -> Sample:
    """Sample ``index`` of ``spec``, drawn from its index alone (:func:`draw_sample`)."""
    return draw_sample(cached_model(spec.model), spec.perturbation, spec.seed, index,
                       spec.settings.duration)

"""Shared fixtures: loaded models and seeded random states."""
from __future__ import annotations

import numpy as np
import pytest

from sim.model import load_model

SEEDS = [0, 1, 2, 3, 4]


@pytest.fixture(scope="session", params=["arm2", "arm3"])
def model(request):
    """Each generated model at its default parameters."""
    return load_model(request.param)


@pytest.fixture(scope="session")
def arm2():
    return load_model("arm2")


def random_state(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q in [-pi, pi] rad, dq in [-3, 3] rad/s, u in [-20, 20] N m."""
    return rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n), rng.uniform(-20, 20, n)

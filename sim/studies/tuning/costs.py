"""The tuning study's measure of a design: MSE and ECI of every case, for many gains at once."""
from __future__ import annotations

import numpy as np

from sim.engine.batch import run_batch
from sim.engine.layout import reference_input
from sim.engine.simulator import Simulator

__all__ = ["tracking_costs", "tracking_cost"]


def tracking_costs(simulator: Simulator, scenarios, thetas=(None,), plants=None):
    """MSE (rad^2) and ECI (N^2 m^2 s) of every scenario, per link, for every gain vector
    and plant.

    Returns two arrays of shape (gains, plants, cases, n) (plants = 1 without ``plants``);
    a run that diverged counts as inf. ``thetas`` are runtime gain vectors (None: the
    simulator's own gains), ``plants`` (P, n_p) plant parameters. The runs go through
    :func:`sim.engine.batch.run_batch` (SIMD lanes where available).
    """
    plant_rows = [None] if plants is None else [np.asarray(p, dtype=float) for p in plants]
    stream = simulator.options.reference_stream  # via points, recordings: sampled per step
    runs = [simulator.prepare(sc.x0, sc if stream else reference_input(sc), p=p, theta=theta)
            for theta in thetas for p in plant_rows for sc in scenarios]
    streams = ([simulator.stream(sc) for _ in thetas for _ in plant_rows for sc in scenarios]
               if stream else None)
    metrics = run_batch(simulator, runs, streams)
    n = simulator.model.n

    def values(m, key):
        return getattr(m, key) if m.completed else np.full(n, np.inf)

    shape = (len(thetas), len(plant_rows), len(scenarios), n)
    return (np.array([values(m, "mse") for m in metrics]).reshape(shape),
            np.array([values(m, "eci") for m in metrics]).reshape(shape))


def tracking_cost(simulator: Simulator, scenarios, theta=None, plants=None):
    """:func:`tracking_costs` for one gain vector: arrays of shape (plants, cases, n)."""
    mse, eci = tracking_costs(simulator, scenarios, [theta], plants)
    return mse[0], eci[0]

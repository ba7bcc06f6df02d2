"""Beyond the paper, on top of the study and the engine.

- :mod:`~sim.extensions.perturbations`: seeded plants, disturbances and noise;
- :mod:`~sim.extensions.robustness`: the Monte Carlo study (local threads or Dask);
- :mod:`~sim.extensions.boundary_layer`: ``sat(s / phi)`` sweeps;
- :mod:`~sim.extensions.optimiser`, :mod:`~sim.extensions.tuning`: OISMC's weights tuned;
- :mod:`~sim.extensions.plots`: their figures.
"""

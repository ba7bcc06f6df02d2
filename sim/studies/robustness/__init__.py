"""Monte Carlo robustness and chattering (``armctl robustness``): perturbed plants, torque
disturbances and noise, locally or on Dask, in bounded memory; the boundary-layer sweep.

spec (:class:`~sim.studies.robustness.spec.RobustnessSpec`), samples (each drawn from its
index), run, records (per-sample results on disk), result (``robustness.json``), report,
figures.
"""

"""What several studies use.

- :mod:`~sim.studies.common.readings`: readings of the paper (named sets of choices);
- :mod:`~sim.studies.common.runs`: a law designed under a reading (the paper's design or
  the arm's), and a run's result;
- :mod:`~sim.studies.common.preflight`: the stability check of every law before a study;
- :mod:`~sim.studies.common.perturbations`: seeded plants, disturbances and noise;
- :mod:`~sim.studies.common.boundary_layer`: ``sat(s / phi)`` sweeps;
- :mod:`~sim.studies.common.gravity_floor`: the energy gravity alone demands;
- :mod:`~sim.studies.common.tables`, :mod:`~sim.studies.common.figures`: text tables and
  shared figures.
"""

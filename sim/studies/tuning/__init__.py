"""Tuning OISMC's weights for least energy at ISMC's accuracy (``armctl tune``).

spec (:class:`~sim.studies.tuning.spec.TuningSpec`), run (the problem and the robustness
check), optimiser (SciPy's differential evolution, memoised), result (``tune.json``),
report, figures.
"""

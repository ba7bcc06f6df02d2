"""The systematic search of the paper's readings (``armctl readings``): every combination of
gravity convention, reading and horizon, scored by its distance to the paper's tables.

spec (:class:`~sim.studies.readings.spec.SearchSettings`), run, result, report, figures.
"""

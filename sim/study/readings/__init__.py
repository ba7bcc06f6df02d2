"""The systematic search of the paper's readings (``python -m sim.readings``).

- :mod:`~sim.study.readings.space`: what the search combines (gravity conventions, variants,
  horizons) and its settings; plain data, so command-line help needs no engine;
- :mod:`~sim.study.readings.search`: the runs, the distances to the paper and the claims under
  every reading (``search_readings``).
"""

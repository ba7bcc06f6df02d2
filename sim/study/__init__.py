"""The paper's study: readings, runs, its published tables, claims, results, report, figures.

- :mod:`~sim.study.variants`: readings of the paper where the text is ambiguous;
- :mod:`~sim.study.runner`: design every controller and run every case (``run_study``);
- :mod:`~sim.study.gravity_floor`: the energy gravity alone demands along a reference;
- :mod:`~sim.study.paper`: the paper's Table 2 and Appendices III-IV, resolution floors, and
  distances to them;
- :mod:`~sim.study.criteria`: printed figures and their tolerance, checked items, verdicts;
- :mod:`~sim.study.claims`: the paper's headline claims, checked (second edition);
- :mod:`~sim.study.readings`: the systematic search of readings (``python -m sim.readings``):
  :mod:`~sim.study.readings.space` what it combines, :mod:`~sim.study.readings.search` the runs;
- :mod:`~sim.study.results`: ``results.json`` and the trajectory files;
- :mod:`~sim.study.report`: text tables; :mod:`~sim.study.plots`: Figs. 5-9.
"""

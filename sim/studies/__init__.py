"""The studies: each a sub-package of the same shape, over the engine and the controllers.

Every study ``sim/studies/<name>/`` has (``tests/test_architecture.py`` checks it):

- ``spec.py``: its settings, a frozen dataclass validated on construction;
- ``run.py``: ``run(spec, ...) -> result``, the whole study (no printing);
- ``result.py``: the result, a dataclass that writes its own JSON (``write(folder)``);
- ``report.py``: its text (and ``figures.py`` its figures).

The studies are :mod:`~sim.studies.paper` (the paper's comparison, ``armctl compare``),
:mod:`~sim.studies.readings`, :mod:`~sim.studies.robustness`, :mod:`~sim.studies.tuning`
and :mod:`~sim.studies.hardware`; :mod:`~sim.studies.common` holds what several use. A study
imports ``common`` and ``paper`` (the paper is what the others re-read), never another
study. ``docs/contributing.md`` walks through adding one.
"""

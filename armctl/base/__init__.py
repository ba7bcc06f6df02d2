"""What both pipelines stand on: :mod:`derive` and :mod:`sim` import this package, it
imports neither (``tests/test_architecture.py`` checks both directions).

- :mod:`armctl.base.tape`: a CasADi function as plain numbers, rebuilt with arithmetic only;
- :mod:`armctl.base.npz`: bounded, deterministic ``.npz`` files of plain arrays.
"""

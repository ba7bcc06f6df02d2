"""armctl, the tool: one ``armctl`` command over the library's entry points.

The library is :mod:`derive` (SymPy derivation, code generation) and :mod:`sim`
(simulation, the paper's study, extensions); :mod:`armctl.cli` dispatches
``armctl <command>`` to their ``main(argv)`` functions and imports nothing else.
"""

"""A designed law as standalone, verified C: the engine's sampled-data controller exported.

``spec`` (what one export is), ``functions`` (the engine's sub-graphs it writes), ``c_body``
(one function's C), ``c_source`` (``<prefix>.h`` and ``<prefix>.c``), ``harness`` (the
harness and its Makefile), ``write`` (design and write) and ``check`` (build, run and compare
with the engine). ``armctl export`` (:mod:`sim.cli.export`) is the command;
``docs/export.md`` the contract.
"""

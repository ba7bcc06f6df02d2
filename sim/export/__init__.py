"""A designed law as standalone, verified C: the engine's sampled-data controller exported.

``spec`` (what one export is), ``functions`` (the engine's sub-graphs it writes), ``c_body``
(one function's C), ``c_source`` (``<prefix>.h`` and ``<prefix>.c``), ``harness`` (the
harness and its Makefile), ``write`` (design and write), ``check`` (build, run and compare
with the engine) and ``targets`` (a Cortex-M7 build's size and stack, the harness on aarch64
under qemu). ``armctl export`` (:mod:`sim.cli.export`) is the command; ``docs/export.md``
the contract.
"""

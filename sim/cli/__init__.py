"""Command-line entry points: thin ``main(argv=None) -> int`` functions over the library.

``python -m sim.compare``, ``python -m sim.readings``, ``python -m sim.robustness`` and
``python -m sim.tune`` are shims onto :mod:`sim.cli.compare`, :mod:`sim.cli.readings`,
:mod:`sim.cli.robustness` and :mod:`sim.cli.tune`. The options the studies share live in
:mod:`sim.cli.options` (argument types in :mod:`armctl.base.argtypes`), the one progress bar
in :mod:`sim.cli.progress`.
"""

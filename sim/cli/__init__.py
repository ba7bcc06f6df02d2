"""Command-line entry points: thin ``main(argv=None) -> int`` functions over the library.

``python -m sim.compare``, ``python -m sim.robustness`` and ``python -m sim.tune`` are
shims onto :mod:`sim.cli.compare`, :mod:`sim.cli.robustness` and :mod:`sim.cli.tune`.
Shared argument types live in :mod:`sim.cli.args`, the one progress bar in
:mod:`sim.cli.progress`.
"""

"""``python -m sim.report``: see :mod:`sim.cli.report`."""
from sim.cli.report import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())

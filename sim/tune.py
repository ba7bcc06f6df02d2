"""``python -m sim.tune``: see :mod:`sim.cli.tune`."""
from sim.cli.tune import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())

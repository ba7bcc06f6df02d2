"""``python -m sim.animate``: see :mod:`sim.cli.animate`."""
from sim.cli.animate import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())

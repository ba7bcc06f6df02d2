"""``python -m sim.hardware``: see :mod:`sim.cli.hardware`."""
from sim.cli.hardware import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())

"""``python -m sim.compare``: see :mod:`sim.cli.compare`."""
from armctl.base.command import run_command
from sim.cli.compare import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

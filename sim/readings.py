"""``python -m sim.readings``: see :mod:`sim.cli.readings`."""
from armctl.base.command import run_command
from sim.cli.readings import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

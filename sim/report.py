"""``python -m sim.report``: see :mod:`sim.cli.report`."""
from armctl.base.command import run_command
from sim.cli.report import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

"""``python -m sim.tune``: see :mod:`sim.cli.tune`."""
from armctl.base.command import run_command
from sim.cli.tune import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

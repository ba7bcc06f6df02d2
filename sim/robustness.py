"""``python -m sim.robustness``: see :mod:`sim.cli.robustness`."""
from armctl.base.command import run_command
from sim.cli.robustness import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

"""``python -m sim.hardware``: see :mod:`sim.cli.hardware`."""
from armctl.base.command import run_command
from sim.cli.hardware import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

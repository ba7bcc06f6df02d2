"""``python -m sim.animate``: see :mod:`sim.cli.animate`."""
from armctl.base.command import run_command
from sim.cli.animate import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

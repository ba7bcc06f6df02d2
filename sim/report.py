"""``python -m sim.report``: see :mod:`sim.cli.report`."""
from sim.cli.args import run_command
from sim.cli.report import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

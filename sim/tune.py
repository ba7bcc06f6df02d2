"""``python -m sim.tune``: see :mod:`sim.cli.tune`."""
from sim.cli.args import run_command
from sim.cli.tune import main

__all__ = ["main"]

if __name__ == "__main__":
    run_command(main)

"""The one list of armctl's commands; ``armctl``, the shims, the Makefile and the tests read it.

Each command is the ``main(argv, prog)`` of one module, imported only when the command
runs (so ``armctl --help`` starts no numerical library). Adding a command is one entry
here plus its module (``docs/contributing.md``): ``armctl NAME`` and ``python -m armctl
NAME`` then run it, ``make NAME`` too when ``make`` is set, and ``tests/test_architecture.py``
checks that the module has ``main``. ``shim`` names the older ``python -m sim.NAME`` entry
kept for the commands that had one.

This file imports nothing, so that ``python3 armctl/commands.py make-targets`` (what the
Makefile runs) needs no installed package.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass

__all__ = ["Command", "COMMANDS"]


@dataclass(frozen=True)
class Command:
    """One command: ``module`` (with ``main(argv, prog)``), one line of ``help``, the legacy
    ``shim`` module (``sim.NAME``) or None, and whether ``make NAME`` runs it with defaults."""

    module: str
    help: str
    shim: str | None = None
    make: bool = False


#: command name -> :class:`Command`, in the order ``armctl --help`` lists them
COMMANDS = {
    "compare": Command("sim.cli.compare", "the paper's study: tables, claims, trajectories, "
                                          "figures, report.html", "sim.compare", make=True),
    "robustness": Command("sim.cli.robustness", "Monte Carlo over plants, disturbances and "
                                                "noise; boundary-layer sweep", "sim.robustness",
                          make=True),
    "tune": Command("sim.cli.tune", "tune OISMC's weights for least energy at ISMC's accuracy",
                    "sim.tune", make=True),
    "hardware": Command("sim.cli.hardware", "MSE, ECI and chattering under torque limits, "
                                            "sampling, delay, encoders and friction",
                        "sim.hardware", make=True),
    "readings": Command("sim.cli.readings", "score every reading of the paper x horizon x "
                                            "gravity convention against its tables",
                        "sim.readings", make=True),
    "check": Command("sim.cli.check", "predict each law's closed-loop stability at the step and "
                                      "sampling used, before any run"),
    "derive": Command("derive.__main__", "derive an arm with SymPy and generate its CasADi "
                                         "functions and C code (python -m derive)"),
    "animate": Command("sim.cli.animate", "draw the arm moving from trajectory files into a "
                                          "GIF, MP4 or HTML file", "sim.animate"),
    "report": Command("sim.cli.report", "rebuild DIR/report.html from DIR/results.json and the "
                                        "files beside it", "sim.report"),
    "identify": Command("sim.cli.identification.identify", "fit a model's inertial and "
                        "friction parameters to recorded joint data"),
    "excite": Command("sim.cli.identification.excite", "design an exciting periodic trajectory "
                      "within the joint limits for identification"),
    "export": Command("sim.cli.export", "export a designed law as standalone, verified C: "
                                        "controller, reference, harness, Makefile"),
}


if __name__ == "__main__":
    if sys.argv[1:] == ["make-targets"]:
        print(" ".join(name for name, c in COMMANDS.items() if c.make))
    elif sys.argv[1:] == ["help"]:
        width = max(map(len, COMMANDS))
        for name, c in COMMANDS.items():
            print(f"  {name:<{width}}  {c.help}" + (f"  (make {name})" if c.make else ""))
    else:
        sys.exit("usage: python3 armctl/commands.py make-targets | help")

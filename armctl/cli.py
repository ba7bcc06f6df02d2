"""``armctl COMMAND [options]``: one command over the ``python -m`` entry points.

Each command of :data:`armctl.commands.COMMANDS` is the ``main(argv, prog)`` of a module,
imported only when that command runs, so that ``armctl --help`` starts no numerical
library. The options are the module's own: ``armctl compare --out res`` is
``python -m sim.compare --out res``.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from armctl.commands import COMMANDS

__all__ = ["main", "run", "COMMANDS"]



class _Parser(argparse.ArgumentParser):
    """Errors are one line (``armctl: error: ...``, exit 2), as every command's are
    (``armctl.base.command.Parser``, not imported here: ``armctl --help`` starts nothing)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="armctl", description="Manipulator control from symbolic model to simulation: "
                                   "derive an arm, compare controllers, see the arm move.",
        epilog="'armctl COMMAND --help' lists the options of a command.")
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, command in COMMANDS.items():
        commands.add_parser(name, help=command.help, add_help=False)
    return parser


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in COMMANDS:
        module = importlib.import_module(COMMANDS[argv[0]].module)
        return module.main(argv[1:], prog=f"armctl {argv[0]}")
    parser = _parser()
    args = parser.parse_args(argv)  # --help, or an unknown command: exits
    if args.version:
        from importlib.metadata import version

        print(f"armctl {version('armctl')}")
        return 0
    parser.error("a COMMAND is required: " + ", ".join(COMMANDS))
    return 2


def run() -> None:
    """The ``armctl`` console script: :func:`main` as a process (see
    :func:`armctl.base.command.run_command`)."""
    from armctl.base.command import run_command

    run_command(main)

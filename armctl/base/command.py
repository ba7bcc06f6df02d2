"""Running a command-line tool: one-line errors, one-line warnings, exit codes.

Shared by ``python -m derive`` and every :mod:`sim` command (and ``armctl``).
"""
from __future__ import annotations

import argparse
import contextlib
import sys
import warnings

__all__ = ["run_command", "Parser", "one_line_warnings"]


def run_command(main, argv=None) -> None:
    """Run a command's ``main`` as a process and exit with its status. A reader of standard
    output that goes away (``... | head``) ends the command quietly with 128 + SIGPIPE, as
    it ends a Unix tool, instead of a traceback; the work in hand is left unfinished (an
    output folder is then not swapped in: :class:`~armctl.base.output_folder.OutputFolder`)."""
    try:
        code = main(argv)
        sys.stdout.flush()  # a pipe closed since the last line fails here, not at exit
    except BrokenPipeError:
        import os
        import signal

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 128 + signal.SIGPIPE
    raise SystemExit(code)


class Parser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line (``prog: error: ...``, exit 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _one_line(message, category, filename, lineno, file=None, line=None):
    print(f"armctl: {message}", file=sys.stderr if file is None else file)


@contextlib.contextmanager
def one_line_warnings():
    """Within the block, show the library's warnings as one ``armctl: ...`` line each."""
    with warnings.catch_warnings():
        warnings.showwarning = _one_line
        yield

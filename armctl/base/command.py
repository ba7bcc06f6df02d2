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
    output folder is then not swapped in: :class:`~armctl.base.output_folder.OutputFolder`).
    A full disk (standard output on ``/dev/full`` too) ends it with one line naming what
    was being written and the free space, exit status 1 (:mod:`armctl.base.disk`)."""
    import os

    where = None  # what was being written, once main has returned: standard output
    try:
        code = main(argv)
        where = "standard output"
        sys.stdout.flush()  # a pipe closed since the last line fails here, not at exit
    except BrokenPipeError:
        import signal

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 128 + signal.SIGPIPE
    except OSError as err:
        from armctl.base.disk import full_message, is_full

        if not is_full(err):
            raise
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # a quiet exit
        where = where or err.filename or ("standard output" if _stdout_is_full()
                                          else os.getcwd())
        print(f"armctl: {full_message(err, where)}", file=sys.stderr)
        code = 1
    raise SystemExit(code)


def _stdout_is_full() -> bool:
    """Whether standard output is what filled up: a device such as ``/dev/full``, or a
    file on a disk with no room left."""
    import os
    import stat

    try:
        info = os.fstat(1)
        if stat.S_ISREG(info.st_mode):
            return os.fstatvfs(1).f_bavail == 0
        return stat.S_ISCHR(info.st_mode) and not os.isatty(1)
    except OSError:
        return False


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

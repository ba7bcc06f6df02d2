"""SIGTERM and SIGINT end a command within a second, whatever it is doing.

Within :func:`signals_end_the_block` a signal (``timeout``, ``kill``, Ctrl-C) does three
things, in this order:

1. it is remembered (:func:`raise_if_interrupted` raises :class:`Interrupted` from then on,
   so code whose callers swallow exceptions, such as CasADi's wrappers, which catch bare
   ``except:``, still stops at its next check: derive checks at every node it translates and
   before its swap);
2. every child process started with :func:`run_child` (the C compiler) is ended with its
   whole process group (``cc1`` and ``as`` too), so none is left running;
3. :class:`Interrupted` is raised in the main thread, so ``finally`` clauses and ``__exit__``
   methods run and remove temporary files (the default SIGTERM ends the process without
   them). Worker threads, which signals do not reach, call :func:`raise_if_interrupted`
   between chunks of work.

The command then exits with status 128 + the signal's number.
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import threading

__all__ = ["Interrupted", "signals_end_the_block", "signals_held", "raise_if_interrupted",
           "run_child", "CAUGHT"]

CAUGHT = (signal.SIGTERM, signal.SIGINT)
_received: list[int] = []  # the signal that ended the command, once one has
_children: set = set()
_lock = threading.Lock()


class Interrupted(SystemExit):
    """A signal ended the command: exit status 128 + the signal's number."""

    def __init__(self, signum: int):
        super().__init__(128 + signum)
        self.signum = signum


def raise_if_interrupted() -> None:
    """Raise :class:`Interrupted` once a signal has ended the command (in any thread)."""
    if _received:
        raise Interrupted(_received[0])


def _end_children() -> None:
    with _lock:
        children = list(_children)
    for child in children:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(child.pid, signal.SIGKILL)


def run_child(args, **kwargs) -> subprocess.CompletedProcess:
    """``subprocess.run(args, capture_output=True, text=True, **kwargs)`` in a process group
    of its own, which a signal ends whole (see the module); raises :class:`Interrupted`
    instead of returning when one has."""
    raise_if_interrupted()
    child = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True, **kwargs)
    with _lock:
        _children.add(child)
    try:
        out, err = child.communicate()
    except BaseException:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(child.pid, signal.SIGKILL)
        child.wait()
        raise
    finally:
        with _lock:
            _children.discard(child)
    raise_if_interrupted()
    return subprocess.CompletedProcess(args, child.returncode, out, err)


@contextlib.contextmanager
def signals_end_the_block(noted=None):
    """Within the block (in the main thread), SIGTERM and SIGINT end the command (see the
    module); ``noted(signum)``, if given, is told first."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if not _received:
            _received.append(signum)
        if noted is not None:
            noted(signum)
        _end_children()
        raise Interrupted(signum)
    previous = {s: signal.signal(s, handler) for s in CAUGHT}
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)
        _received.clear()


@contextlib.contextmanager
def signals_held():
    """Within the block, SIGTERM and SIGINT wait (they are delivered when it ends)."""
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, CAUGHT)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)

"""A command's ``--out`` folder: checked before any work, filled aside, swapped in whole.

:class:`OutputFolder` refuses, before anything runs, an ``--out`` that names a file, that
holds files armctl did not write (a folder armctl wrote carries the marker
:data:`MARKER`), whose parent cannot be created or written, or whose disk has no room for
the projected outputs; the marker lists what armctl wrote, so a file added to its folder
is refused too, never replaced. The command then writes into a sibling temporary folder
``.<name>.tmp-<pid>-<random>``; only when it succeeds does that folder replace ``--out``
(two renames), so an interrupted run leaves the previous results untouched and its own
partial results unmistakably named. Temporary folders left by processes that no longer
run (``.tmp-`` and ``.old-``, named with their process id) are removed when the next
command starts there. While the block runs, SIGTERM and SIGINT (``timeout``, ``kill``,
Ctrl-C) end the command with one line and exit status 128 + the signal's number, after
removing the temporary folder; only SIGKILL (which no process can catch) leaves one
behind, for the next run to clean.
"""
from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import sys
import tempfile
import threading
from pathlib import Path

__all__ = ["OutputFolder", "MARKER", "human_bytes", "check_output_file", "check_writable",
           "name_problem", "Interrupted", "leftover_name", "remove_leftovers",
           "signals_end_the_block", "signals_held", "writable_parent"]

#: File that marks a folder as armctl's output (its text names the tool that wrote it).
MARKER = ".armctl-output"
_MARGIN = 1.10  # room asked for beyond the projected size


def human_bytes(count: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if count < 1000 or unit == "TB":
            return f"{count:.0f} {unit}" if unit == "B" else f"{count:.1f} {unit}"
        count /= 1000


def _writable(folder: Path) -> bool:
    """Whether a folder can be made in ``folder`` (tried: permissions alone do not tell on
    read-only or virtual file systems, nor for root)."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".armctl-probe-", dir=folder))
    except OSError:
        return False
    return True


def _foreign(folder: Path) -> str | None:
    """The first entry of ``folder`` armctl did not write, or None: anything, without the
    :data:`MARKER`; else an entry its list (the lines after the tool's name) does not hold
    (a marker without a list, as older versions wrote, vouches for the whole folder)."""
    try:
        entries = sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))
        marker = folder / MARKER
        listed = marker.read_text(errors="replace").splitlines()[1:] if marker.is_file() else None
    except OSError as err:
        return f"entries it cannot read ({err.strerror or err})"
    if listed is None:
        return entries[0] if entries else None
    if not listed:
        return None
    known = set(listed) | {MARKER}
    return next((e for e in entries if e not in known), None)


def _existing_ancestor(path: Path) -> Path | None:
    """The nearest folder at or above ``path`` that exists (None if a file is in the way)."""
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate if candidate.is_dir() else None
    return None


def writable_parent(path: Path) -> bool:
    """Whether ``path`` can be created: the nearest existing folder above it can be written."""
    existing = _existing_ancestor(Path(path).absolute().parent)
    return existing is not None and _writable(existing)


def check_writable(parser, flag: str, folder: Path) -> None:
    """``parser.error`` unless ``folder`` exists, or can be created, and can be written."""
    existing = _existing_ancestor(Path(folder).absolute())
    if existing is None or not _writable(existing):
        parser.error(f"argument {flag}: cannot write into {folder}: "
                     f"{existing or 'a file on its path'} is not a writable folder")


def check_output_file(parser, flag: str, path: Path) -> None:
    """``parser.error`` unless ``path`` can be written as a file (before any work)."""
    path = Path(path)
    problem = name_problem(path)
    if problem:
        parser.error(f"argument {flag}: cannot create {path}: {problem}")
    if path.is_dir():
        parser.error(f"argument {flag}: {path} is a folder; name a file")
    check_writable(parser, flag, path.absolute().parent)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class Interrupted(SystemExit):
    """A signal ended the command: exit status 128 + the signal's number."""

    def __init__(self, signum: int):
        super().__init__(128 + signum)
        self.signum = signum


def _interrupt(signum, frame):
    raise Interrupted(signum)


_CAUGHT = (signal.SIGTERM, signal.SIGINT)


#: Longest file name and path the file system takes (POSIX's usual limits, and Linux's).
_NAME_MAX, _PATH_MAX = 255, 4096
#: Bytes a temporary sibling may add to a name: a folder's ``.<name>.tmp-<pid>-<8 hex>``,
#: a file's ``.<name>.<8 random>.tmp<suffix>`` (:mod:`sim.core.outputs`), with room to spare.
_LEFTOVER_EXTRA = 32


def name_problem(path: Path) -> str | None:
    """Why ``path`` cannot be written as an output folder or file whatever the permissions
    (a name longer than the file system takes once its temporary sibling's additions are
    counted), or None."""
    path = Path(path).absolute()
    if len(os.fsencode(str(path))) + _LEFTOVER_EXTRA > _PATH_MAX:
        return f"its path is longer than the {_PATH_MAX} bytes a path may have"
    for part in path.parts:
        if len(os.fsencode(part)) > _NAME_MAX:
            return f"the name {part[:40]!r}... is longer than {_NAME_MAX} bytes"
    limit = _NAME_MAX - _LEFTOVER_EXTRA
    if len(os.fsencode(path.name)) > limit:
        return (f"its name is {len(os.fsencode(path.name))} bytes; at most {limit} (the "
                "temporary name it is first written under adds to it)")
    return None


def leftover_name(path: Path, kind: str) -> Path:
    """A fresh sibling name ``.<name>.<kind>-<pid>-<random>`` of ``path`` (``kind``: ``tmp``
    for results being written, ``old`` for replaced ones being removed)."""
    path = Path(path).absolute()
    return path.parent / f".{path.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}"


def remove_leftovers(path: Path) -> None:
    """Remove the siblings :func:`leftover_name` gave ``path`` in processes that no longer run."""
    path = Path(path).absolute()
    if not path.parent.is_dir():
        return
    for kind in ("tmp", "old"):
        for stale in path.parent.glob(f".{path.name}.{kind}-*"):
            try:
                pid = int(stale.name.rsplit(f".{kind}-", 1)[1].split("-")[0])
            except (IndexError, ValueError):
                continue
            if not _alive(pid):
                shutil.rmtree(stale, ignore_errors=True)


@contextlib.contextmanager
def signals_end_the_block(noted=None):
    """Within the block (in the main thread), SIGTERM and SIGINT raise :class:`Interrupted`,
    so that ``finally`` clauses and ``__exit__`` methods run (the default SIGTERM ends the
    process without them); ``noted(signum)``, if given, is told first."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if noted is not None:
            noted(signum)
        _interrupt(signum, frame)
    previous = {s: signal.signal(s, handler) for s in _CAUGHT}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextlib.contextmanager
def signals_held():
    """Within the block, SIGTERM and SIGINT wait (they are delivered when it ends)."""
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _CAUGHT)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


class OutputFolder:
    """The output folder ``path`` of ``tool``; ``parser.error`` reports what is wrong with it.

    Use as ``with OutputFolder(...) as folder:`` and write into ``folder``; it becomes
    ``path`` when the block ends without an exception and is removed otherwise.
    """

    def __init__(self, parser, flag: str, path: Path, tool: str, projected_bytes: int = 0,
                 hint: str = "simulate less"):
        self.path, self.tool, self.projected = Path(path), tool, int(projected_bytes)
        self.hint, self.signal = hint, None
        self._check(parser, flag)
        self._clean_leftovers()
        self.temporary: Path | None = None

    def _check(self, parser, flag: str) -> None:
        path = self.path
        problem = name_problem(path)
        if problem:
            parser.error(f"argument {flag}: cannot create {path}: {problem}")
        if path.exists() and not path.is_dir():
            parser.error(f"argument {flag}: {path} is a file, not a folder")
        if path.is_dir():
            foreign = _foreign(path)
            if foreign:
                parser.error(f"argument {flag}: {path} holds {foreign}, which armctl did not "
                             "write; choose an empty or new folder (armctl replaces only its "
                             "own results)")
        parent = path.absolute().parent
        existing = _existing_ancestor(parent)
        if existing is None or not _writable(existing):
            parser.error(f"argument {flag}: cannot create {path}: "
                         f"{existing or 'a file on its path'} is not a writable folder")
        if self.projected:
            free = shutil.disk_usage(existing).free
            if free < self.projected * _MARGIN:
                parser.error(f"argument {flag}: the outputs need about "
                             f"{human_bytes(self.projected)}, plus {_MARGIN - 1:.0%} to spare, "
                             f"but {existing} has {human_bytes(free)} free ({self.hint})")

    def _clean_leftovers(self) -> None:
        remove_leftovers(self.path)

    def __enter__(self) -> Path:
        parent = self.path.absolute().parent
        parent.mkdir(parents=True, exist_ok=True)
        self._signals = signals_end_the_block(self._noted)
        self._signals.__enter__()
        try:
            self.temporary = leftover_name(self.path, "tmp")
            self.temporary.mkdir()  # mode 0o777 less the umask, like any new folder
            (self.temporary / MARKER).write_text(f"{self.tool}\n")
        except BaseException:
            self._signals.__exit__(None, None, None)
            raise
        return self.temporary

    def _noted(self, signum: int) -> None:
        self.signal = signum

    def stop_point(self) -> None:
        """Raise :class:`Interrupted` once a signal has ended the command: for the worker
        threads of a run, which signals do not reach (call it between chunks of work)."""
        if self.signal is not None:
            raise Interrupted(self.signal)

    def __exit__(self, kind, value, traceback) -> bool:
        try:
            return self._finish(kind, value)
        finally:
            self._signals.__exit__(None, None, None)

    def _finish(self, kind, value) -> bool:
        if kind is not None:
            shutil.rmtree(self.temporary, ignore_errors=True)
            if isinstance(value, Interrupted):
                print(f"armctl: interrupted by {signal.Signals(value.signum).name}; "
                      f"{self.path} is as it was before this run", file=sys.stderr)
            return False
        written = sorted(p.relative_to(self.temporary).as_posix()
                         for p in self.temporary.rglob("*") if p.name != MARKER)
        (self.temporary / MARKER).write_text("\n".join([self.tool, *written]) + "\n")
        old = None
        with signals_held():  # the swap is not cut short
            if self.path.exists():
                old = leftover_name(self.path, "old")
                os.rename(self.path, old)
            os.rename(self.temporary, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return False

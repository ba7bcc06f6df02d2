"""A command's ``--out`` folder: checked before any work, filled aside, swapped in whole.

:class:`OutputFolder` refuses, before anything runs, an ``--out`` that names a file, that
holds anything armctl cannot prove it wrote (:func:`armctl.base.ownership.foreign_entry`: the
marker :data:`MARKER` holds a signed list of the files armctl wrote, with their SHA-256), that
is the current folder or holds it, that lies inside a generated model's folder, whose parent
cannot be created or written, or whose disk has no room for the projected outputs. The
command then writes into a locked sibling temporary folder ``.<name>.tmp-<pid>-<random>``
(:mod:`armctl.base.leftovers`); only when it succeeds does that folder replace ``--out`` (two
renames). At the swap the old folder is checked again, after it is renamed aside: if it
gained or changed anything meanwhile, it is put back as it was, and the results are kept
in ``<name>.<date>-<time>`` beside it, with one line (exit status 1). An interrupted run
leaves the previous results untouched and its own partial results unmistakably named;
temporary folders no process holds any more are removed when the next command starts there.
While the block runs, SIGTERM and SIGINT (``timeout``, ``kill``, Ctrl-C) end the command
with one line and exit status 128 + the signal's number, after removing the temporary
folder; only SIGKILL (which no process can catch) leaves one behind, for the next run to
clean.
"""
from __future__ import annotations

import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

from armctl.base.disk import DiskFull, full_message, human_bytes, is_full
from armctl.base.interrupts import Interrupted, signals_end_the_block, signals_held
from armctl.base.leftovers import (
    leftover_name,
    lock_folder,
    make_temporary,
    release,
    remove_leftovers,
)
from armctl.base.ownership import MARKER, foreign_entry, write_marker

__all__ = ["OutputFolder", "MARKER", "human_bytes", "check_output_file", "check_writable",
           "name_problem", "Interrupted", "leftover_name", "remove_leftovers",
           "signals_end_the_block", "signals_held", "writable_parent", "SwapRefused",
           "placement_problem"]

_MARGIN = 1.10  # room asked for beyond the projected size
#: The file that marks a generated model's folder (:mod:`derive.codegen.artifacts`).
_MODEL_MANIFEST = "manifest.json"


def _writable(folder: Path) -> bool:
    """Whether a folder can be made in ``folder`` (tried: permissions alone do not tell on
    read-only or virtual file systems, nor for root)."""
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".armctl-probe-", dir=folder))
    except OSError:
        return False
    return True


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


def _model_folder_above(path: Path) -> Path | None:
    """The nearest folder at or above ``path`` holding a generated model (a
    ``manifest.json`` beside a ``tapes.npz``), or None."""
    for candidate in (path, *path.parents):
        if (candidate / _MODEL_MANIFEST).is_file() and (candidate / "tapes.npz").is_file():
            return candidate
    return None


def placement_problem(path: Path) -> str | None:
    """Why ``path`` cannot be an output folder wherever it is: it is the current folder or
    holds it (the swap would pull the folder from under the shell), or it lies inside a
    generated model's folder (which would then no longer load); or None."""
    resolved = Path(path).resolve()
    cwd = Path.cwd().resolve()
    if resolved == cwd or resolved in cwd.parents:
        where = "the current folder" if resolved == cwd else "a folder holding the current one"
        return (f"{path} is {where}; name a new folder, e.g. {path}/results (the results "
                "replace the whole folder)")
    model = _model_folder_above(resolved.parent)
    if model is not None:
        return (f"{path} lies inside the generated model folder {model} (the model would no "
                "longer load); choose a folder outside it")
    return None


class SwapRefused(SystemExit):
    """``--out`` changed while the command ran: it is left as it was, the results are kept
    beside it (exit status 1)."""

    def __init__(self):
        super().__init__(1)


def _aside(path: Path) -> Path:
    """A new sibling ``<name>.<date>-<time>[-k]`` of ``path`` for results that cannot go there."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    candidate = path.parent / f"{path.name}.{stamp}"
    count = 1
    while candidate.exists():
        count += 1
        candidate = path.parent / f"{path.name}.{stamp}-{count}"
    return candidate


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
        self._lock: int | None = None

    def _check(self, parser, flag: str) -> None:
        path = self.path
        problem = name_problem(path)
        if problem:
            parser.error(f"argument {flag}: cannot create {path}: {problem}")
        if path.exists() and not path.is_dir():
            parser.error(f"argument {flag}: {path} is a file, not a folder")
        problem = placement_problem(path)
        if problem:
            parser.error(f"argument {flag}: {problem}")
        if path.is_dir():
            foreign = foreign_entry(path)
            if foreign:
                parser.error(f"argument {flag}: {path} holds {foreign}; choose an empty or "
                             "new folder (armctl replaces only its own results)")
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
            self.temporary, self._lock = make_temporary(self.path)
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
            release(self._lock)
            self._signals.__exit__(None, None, None)

    def _finish(self, kind, value) -> bool:
        if kind is not None:
            shutil.rmtree(self.temporary, ignore_errors=True)
            if isinstance(value, Interrupted):
                print(f"armctl: interrupted by {signal.Signals(value.signum).name}; "
                      f"{self.path} is as it was before this run", file=sys.stderr)
            if is_full(value):
                self._full(value)
            return False
        try:
            write_marker(self.temporary, self.tool)
        except OSError as err:
            shutil.rmtree(self.temporary, ignore_errors=True)
            if is_full(err):
                self._full(err)
            raise
        with signals_held():  # the swap is not cut short
            old, old_lock = self._set_aside()
            foreign = foreign_entry(old) if old is not None else None
            if foreign is not None:
                os.rename(old, self.path)  # as it was
                release(old_lock)
                aside = _aside(self.path)
                os.rename(self.temporary, aside)
                print(f"armctl: {self.path} changed during the run (it holds {foreign}), so it "
                      f"is left as it was; this run's results are in {aside}", file=sys.stderr)
                raise SwapRefused()
            os.rename(self.temporary, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
            release(old_lock)
        return False

    def _full(self, err: OSError):
        """One line for a full disk (the temporary folder is gone by now), exit status 1."""
        written = str(err.filename).replace(str(self.temporary), str(self.path)) \
            if err.filename is not None else None
        print(f"armctl: {full_message(err, self.path, written)}; {self.path} is as it was "
              "before this run", file=sys.stderr)
        raise DiskFull() from None

    def _set_aside(self) -> tuple[Path | None, int | None]:
        """Rename the existing ``--out`` (locked, so no cleaner takes it) to an ``.old-``
        sibling, where nothing can be added to it by its name any more."""
        if not self.path.exists():
            return None, None
        lock = lock_folder(self.path, wait=True)
        old = leftover_name(self.path, "old")
        try:
            os.rename(self.path, old)
        except BaseException:
            release(lock)
            raise
        return old, lock

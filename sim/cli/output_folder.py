"""A command's ``--out`` folder: checked before any work, filled aside, swapped in whole.

:class:`OutputFolder` refuses, before anything runs, an ``--out`` that names a file, that
holds files armctl did not write (a folder armctl wrote carries the marker
:data:`MARKER`), whose parent cannot be created or written, or whose disk has no room for
the projected outputs. The command then writes into a sibling temporary folder
``.<name>.tmp-<pid>-<random>``; only when it succeeds does that folder replace ``--out``
(two renames), so an interrupted run leaves the previous results untouched and its own
partial results unmistakably named. Temporary folders left by processes that no longer
run (``.tmp-`` and ``.old-``, named with their process id) are removed when the next
command starts there.
"""
from __future__ import annotations

import os
import secrets
import shutil
import tempfile
from pathlib import Path

__all__ = ["OutputFolder", "MARKER", "human_bytes"]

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


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class OutputFolder:
    """The output folder ``path`` of ``tool``; ``parser.error`` reports what is wrong with it.

    Use as ``with OutputFolder(...) as folder:`` and write into ``folder``; it becomes
    ``path`` when the block ends without an exception and is removed otherwise.
    """

    def __init__(self, parser, flag: str, path: Path, tool: str, projected_bytes: int = 0):
        self.path, self.tool, self.projected = Path(path), tool, int(projected_bytes)
        self._check(parser, flag)
        self._clean_leftovers()
        self.temporary: Path | None = None

    def _check(self, parser, flag: str) -> None:
        path = self.path
        if path.exists() and not path.is_dir():
            parser.error(f"argument {flag}: {path} is a file, not a folder")
        if path.is_dir() and any(path.iterdir()) and not (path / MARKER).is_file():
            parser.error(f"argument {flag}: {path} holds files armctl did not write; choose an "
                         "empty or new folder (armctl replaces only its own results)")
        parent = path.absolute().parent
        existing = next((p for p in (parent, *parent.parents) if p.exists()), None)
        if existing is None or not existing.is_dir() or not _writable(existing):
            parser.error(f"argument {flag}: cannot create {path}: {existing} is not a writable "
                         "folder")
        if self.projected:
            free = shutil.disk_usage(existing).free
            if free < self.projected * _MARGIN:
                parser.error(f"argument {flag}: the outputs need about "
                             f"{human_bytes(self.projected)} but {existing} has "
                             f"{human_bytes(free)} free (keep fewer samples with --save-every, "
                             "or simulate less)")

    def _clean_leftovers(self) -> None:
        parent = self.path.absolute().parent
        if not parent.is_dir():
            return
        for kind in ("tmp", "old"):
            for stale in parent.glob(f".{self.path.name}.{kind}-*"):
                try:
                    pid = int(stale.name.rsplit(f".{kind}-", 1)[1].split("-")[0])
                except (IndexError, ValueError):
                    continue
                if not _alive(pid):
                    shutil.rmtree(stale, ignore_errors=True)

    def __enter__(self) -> Path:
        parent = self.path.absolute().parent
        parent.mkdir(parents=True, exist_ok=True)
        self.temporary = parent / f".{self.path.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
        self.temporary.mkdir()  # mode 0o777 less the umask, like any new folder
        (self.temporary / MARKER).write_text(f"{self.tool}\n")
        return self.temporary

    def __exit__(self, kind, value, traceback) -> bool:
        if kind is not None:
            shutil.rmtree(self.temporary, ignore_errors=True)
            return False
        old = None
        if self.path.exists():
            old = self.path.absolute().parent / f".{self.path.name}.old-{os.getpid()}-" \
                                                  f"{secrets.token_hex(4)}"
            os.rename(self.path, old)
        os.rename(self.temporary, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return False

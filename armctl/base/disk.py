"""A full disk named in one line: which path, and how much room is left.

A write that fails with ``ENOSPC`` (no space left on the device) or ``EDQUOT`` (over the
quota) is reported as one line naming the path being written and the free space of the
disk that holds it (:func:`full_message`), instead of a traceback; the commands have
removed what they wrote by then, so nothing is left half-written.
"""
from __future__ import annotations

import errno
import shutil
from pathlib import Path

__all__ = ["is_full", "full_message", "human_bytes", "free_bytes", "DiskFull"]

_FULL = (errno.ENOSPC, errno.EDQUOT)


def human_bytes(count: float) -> str:
    """``count`` bytes as ``"512 B"``, ``"1.5 MB"`` (powers of 1000)."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if count < 1000 or unit == "TB":
            return f"{count:.0f} {unit}" if unit == "B" else f"{count:.1f} {unit}"
        count /= 1000


def is_full(err: BaseException | None) -> bool:
    """Whether ``err`` is a write that found the disk (or the quota) full."""
    return isinstance(err, OSError) and err.errno in _FULL


def free_bytes(path: Path) -> int | None:
    """Free bytes on the disk of ``path`` (its nearest existing folder), or None."""
    for candidate in (Path(path).absolute(), *Path(path).absolute().parents):
        try:
            return shutil.disk_usage(candidate).free
        except OSError:
            continue
    return None


def full_message(err: OSError, path: Path | str, what: str | None = None) -> str:
    """``"no space left on the disk of PATH (writing FILE; 12 kB free)"``."""
    cause = "the disk quota is used up" if err.errno == errno.EDQUOT else "no space left"
    if str(path) == "standard output":
        return f"{cause} on standard output (what it is written to is full)"
    target = what or (err.filename if err.filename is not None else path)
    free = free_bytes(Path(path))
    room = "" if free is None else f"; {human_bytes(free)} free"
    return f"{cause} on the disk of {path} (writing {target}{room})"


class DiskFull(SystemExit):
    """The disk filled up: the command ends with exit status 1 after one line."""

    def __init__(self):
        super().__init__(1)

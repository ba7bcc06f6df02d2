"""Writing output files atomically: JSON results, arrays, figures and animations.

Every file is written to a temporary name in its folder and renamed into place,
so readers never see half a file and an interrupted write leaves the old one.
Files get the mode a plain ``open()`` would give them, ``0o666`` less the umask
(0644 under the usual 022), not the 0600 of :func:`tempfile.mkstemp`.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
import threading
from pathlib import Path

import numpy as np

__all__ = ["atomic_write", "atomic_path", "file_mode", "write_json", "to_json", "StreamedList", "plain"]

_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    """The process's umask, read without changing it where Linux tells it (/proc)."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _UMASK_LOCK:  # elsewhere the only way to read it is to set it and put it back
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def file_mode() -> int:
    """Permission bits of a new regular file: ``0o666 & ~umask``."""
    return 0o666 & ~_umask()


def _temporary(path: Path) -> str:
    """A new, empty temporary file beside ``path`` (same suffix, for writers that go by
    it), already given :func:`file_mode`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{path.suffix}")
    try:
        os.fchmod(fd, file_mode())
    finally:
        os.close(fd)
    return tmp


@contextlib.contextmanager
def atomic_path(path: Path):
    """Yield a temporary file name beside ``path`` for a writer that wants a name, not a
    handle; rename it to ``path`` when the block succeeds, remove it when it fails."""
    path = Path(path)
    tmp = _temporary(path)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write(path: Path, write) -> None:
    """Call ``write(handle)`` on a binary temporary file beside ``path``, then rename it."""
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        write(handle)


class StreamedList(list):
    """A list of ``length`` items that :func:`write_json` writes as ``items()`` makes them,
    one at a time, so that a file with millions of records never holds them all.

    ``items`` is a callable returning a fresh iterator of exactly ``length`` items. (The
    standard ``json`` encoder asks a list for its truth and iterates it; this subclass
    answers both without storing anything.)
    """

    def __init__(self, length: int, items):
        super().__init__()
        self._length, self._items = int(length), items

    def __len__(self) -> int:
        return self._length

    def __bool__(self) -> bool:
        return self._length > 0

    def __iter__(self):
        return iter(self._items())


def to_json(value):
    """NaN/inf to None, NumPy scalars and arrays to Python, recursively (strict JSON);
    a :class:`StreamedList` stays streamed (its items are converted as they come)."""
    if isinstance(value, StreamedList):
        return StreamedList(len(value), lambda: (to_json(v) for v in value))
    if isinstance(value, dict):
        return {k: to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def plain(data: dict) -> dict:
    """``data`` as :func:`write_json` writes it and ``json.load`` reads it back (strict JSON:
    NaN and inf as None, tuples as lists, keys as strings and sorted), without touching a file."""
    return json.loads(json.dumps(to_json(data), allow_nan=False, sort_keys=True))


def write_json(path: Path, data: dict) -> None:
    """Strict JSON (no NaN), sorted keys, written atomically; the text of
    ``json.dumps(data, indent=1, sort_keys=True)``, written piece by piece as the encoder
    makes it (so :class:`StreamedList` items are never all in memory)."""
    encoder = json.JSONEncoder(indent=1, sort_keys=True, allow_nan=False)

    def write(handle) -> None:
        for piece in encoder.iterencode(to_json(data)):
            handle.write(piece.encode())
        handle.write(b"\n")
    atomic_write(Path(path), write)

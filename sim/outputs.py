"""Writing output files atomically: JSON results, arrays and figures.

Every file is written to a temporary name in its folder and renamed into place,
so readers never see half a file and an interrupted write leaves the old one.
"""
from __future__ import annotations

import functools
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["atomic_write", "write_json", "to_json", "publish", "file_mode"]


@functools.lru_cache(maxsize=1)
def _umask() -> int:
    """The process's umask, read without changing it where the system allows."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_mode() -> int:
    """The mode a new file gets from ``open``: ``0o666`` less the umask (0o644 under 022)."""
    return 0o666 & ~_umask()


def publish(path: Path) -> None:
    """Give a file made by ``mkstemp`` (mode 0o600) the mode the umask gives new files."""
    os.chmod(path, file_mode())


def atomic_write(path: Path, write) -> None:
    """Call ``write(handle)`` on a binary temporary file beside ``path``, then rename it
    (the file ends with the mode the umask gives new files)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
        publish(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def to_json(value):
    """NaN/inf to None, NumPy scalars and arrays to Python, recursively (strict JSON)."""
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


def write_json(path: Path, data: dict) -> None:
    """Strict JSON (no NaN), sorted keys, written atomically."""
    text = json.dumps(to_json(data), indent=1, sort_keys=True, allow_nan=False) + "\n"
    atomic_write(Path(path), lambda h: h.write(text.encode()))

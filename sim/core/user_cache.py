"""The user's cache folder, and small results remembered there between runs.

Compiled closed loops (:mod:`sim.engine.backends.cache`) and designed gains
(:func:`remembered`) live in ``$ARMCTL_CACHE``, else ``$XDG_CACHE_HOME/armctl``, else
``~/.cache/armctl``: never inside the installed package. Everything kept there is
determined by its key; an entry that cannot be read is computed again.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from sim.core.outputs import atomic_write

__all__ = ["cache_dir", "remembered"]


def cache_dir() -> Path:
    """``$ARMCTL_CACHE`` if set, else ``$XDG_CACHE_HOME/armctl``, else ``~/.cache/armctl``.

    The user's cache directory, never the installed package; as the XDG Base Directory
    specification asks, an empty or relative ``$XDG_CACHE_HOME`` is ignored.
    """
    if os.environ.get("ARMCTL_CACHE"):
        return Path(os.environ["ARMCTL_CACHE"])
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "armctl"


def remembered(kind: str, key_parts, compute) -> np.ndarray:
    """``compute()`` (an array), kept under ``<cache>/<kind>/<sha256 of key_parts>.npy`` so that
    the next call with the same key reads it instead. ``key_parts`` must determine the result
    (arrays are hashed with their shape and bytes). A cache that cannot be written is
    skipped: the result is then computed every time."""
    digest = hashlib.sha256(kind.encode())
    for part in key_parts:
        if isinstance(part, np.ndarray):
            digest.update(str((part.dtype.str, part.shape)).encode() + part.tobytes())
        else:
            digest.update(repr(part).encode())
        digest.update(b"\0")
    path = cache_dir() / kind / f"{digest.hexdigest()}.npy"
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError):
        pass
    value = np.asarray(compute())
    try:
        atomic_write(path, lambda handle: np.save(handle, value, allow_pickle=False))
    except OSError:
        pass
    return value

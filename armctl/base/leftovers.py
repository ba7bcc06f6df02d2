"""Temporary sibling folders, held with a lock while in use, removed once nobody holds them.

An output is written into ``.<name>.tmp-<pid>-<random>`` beside ``<name>``; a replaced output
is renamed ``.<name>.old-<pid>-<random>`` while it is removed. The process using such a folder
holds an exclusive ``flock`` on the folder itself (:func:`lock_folder`), from before the folder
gets its name until it is gone or renamed to ``<name>``; the lock follows the folder through
renames and ends with the process, however it ends (SIGKILL too). A leftover is stale, and
:func:`remove_leftovers` removes it, only when its lock can be taken: a run in another PID
namespace, or on another machine sharing the folder, holds its lock and is left alone, where a
check of the process id alone would take it for dead. A folder is created under a name the
cleaner does not touch (``.<name>.new-*``) and renamed once locked, so there is no moment when
a live temporary folder is unlocked. Where the file system has no ``flock`` (some network
file systems), the process id in the name decides, as before.
"""
from __future__ import annotations

import errno
import fcntl
import os
import secrets
import shutil
import tempfile
import time
from pathlib import Path

__all__ = ["leftover_name", "make_temporary", "lock_folder", "release", "remove_leftovers",
           "NEW_GRACE"]

#: Seconds a ``.new-`` folder (created, not yet locked and named) is left alone.
NEW_GRACE = 60.0


def leftover_name(path: Path, kind: str) -> Path:
    """A fresh sibling name ``.<name>.<kind>-<pid>-<random>`` of ``path`` (``kind``: ``tmp``
    for results being written, ``old`` for replaced ones being removed)."""
    path = Path(path).absolute()
    return path.parent / f".{path.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}"


def lock_folder(folder: Path, wait: bool = False) -> int | None:
    """An open descriptor of ``folder`` holding an exclusive ``flock`` on it (keep it open
    while the folder is in use; :func:`release` ends it); None when another process holds
    the lock (``wait=False``). Raises OSError where locks are not supported."""
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
    except BlockingIOError:
        os.close(fd)
        return None
    except BaseException:
        os.close(fd)
        raise
    return fd


def release(fd: int | None) -> None:
    """Close a descriptor from :func:`lock_folder` (ending its lock)."""
    if fd is not None:
        os.close(fd)


def make_temporary(path: Path) -> tuple[Path, int]:
    """A new, empty, locked temporary sibling ``.<name>.tmp-<pid>-<random>`` of ``path`` and
    the descriptor holding its lock."""
    path = Path(path).absolute()
    fresh = Path(tempfile.mkdtemp(prefix=f".{path.name}.new-", dir=path.parent))
    os.chmod(fresh, 0o777 & ~_umask())  # like any new folder (mkdtemp makes it 0o700)
    try:
        fd = lock_folder(fresh, wait=True)
        final = leftover_name(path, "tmp")
        os.rename(fresh, final)
    except BaseException:
        shutil.rmtree(fresh, ignore_errors=True)
        raise
    return final, fd


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _pid_of(name: str, kind: str) -> int | None:
    try:
        return int(name.rsplit(f".{kind}-", 1)[1].split("-")[0])
    except (IndexError, ValueError):
        return None


def _remove_if_unheld(stale: Path, kind: str) -> None:
    try:
        fd = lock_folder(stale)
    except OSError as err:
        if err.errno in (errno.ENOENT, errno.ENOTDIR):
            return  # gone, or renamed into place, meanwhile
        pid = _pid_of(stale.name, kind)  # no flock here: the process id decides
        if pid is not None and not _alive(pid):
            shutil.rmtree(stale, ignore_errors=True)
        return
    if fd is None:
        return  # in use
    try:
        if kind != "new" or time.time() - os.fstat(fd).st_mtime > NEW_GRACE:
            shutil.rmtree(stale, ignore_errors=True)
    finally:
        release(fd)


def remove_leftovers(path: Path) -> None:
    """Remove the temporary siblings of ``path`` that no process holds (see the module)."""
    path = Path(path).absolute()
    if not path.parent.is_dir():
        return
    for kind in ("tmp", "old", "new"):
        for stale in path.parent.glob(f".{path.name}.{kind}-*"):
            if stale.is_dir() and not stale.is_symlink():
                _remove_if_unheld(stale, kind)

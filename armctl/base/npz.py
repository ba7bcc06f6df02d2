"""``.npz`` files of plain arrays: read with size limits, written byte for byte the same.

An ``.npz`` is a zip of ``.npy`` members. :func:`read_npz` looks at the zip's directory
before it loads anything: every member must be a ``NAME.npy`` whose uncompressed size is at
most ``max_member`` bytes, and all of them together at most ``max_total`` (so a small
compressed file cannot expand into gigabytes), and members are loaded with
``allow_pickle=False`` (an object array, which would run pickled code, is refused). With
``max_ratio``, a compressed member that expands more than that many times is refused too (a
zip bomb: 1.9 MB of zeros that would be 2 GB; armctl stores members uncompressed, and real
numbers compress a few times at most). :func:`npz_headers` reads the members' shapes and
types alone, so a reader can check that they fit together before it loads any.
:func:`write_npz` stores members uncompressed with a fixed timestamp, so the same arrays
give the same bytes (``make derive`` is deterministic).
"""
from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np

__all__ = ["NpzError", "read_npz", "npz_headers", "write_npz", "MAX_MEMBER", "MAX_TOTAL",
           "MAX_RATIO"]

#: Default limits of :func:`read_npz` (bytes, uncompressed).
MAX_MEMBER = 4 << 30
MAX_TOTAL = 8 << 30
#: Largest expansion of a compressed member that readers of runs accept.
MAX_RATIO = 100
_EPOCH = (1980, 1, 1, 0, 0, 0)


class NpzError(ValueError):
    """Not an ``.npz`` of plain arrays within the limits."""


def _check_ratio(path: Path, infos, max_ratio: float | None) -> None:
    if max_ratio is None:
        return
    for info in infos:
        if info.compress_type != zipfile.ZIP_STORED \
                and info.file_size > max_ratio * info.compress_size + 4096:
            raise NpzError(f"{path}: member {info.filename} expands {info.compress_size} bytes "
                           f"into {info.file_size} (over {max_ratio:g} times: a zip bomb?)")


def npz_headers(path: Path, names=None) -> dict:
    """``{name: (shape, dtype)}`` of the ``.npy`` members of ``path`` (only ``names`` if
    given), read from their headers without loading any data; :class:`NpzError` as
    :func:`read_npz`."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as z:
            out = {}
            for info in z.infolist():
                name = info.filename[:-4]
                if info.is_dir() or not info.filename.endswith(".npy") or \
                        (names is not None and name not in names):
                    continue
                with z.open(info) as member:
                    version = np.lib.format.read_magic(member)
                    read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                            else np.lib.format.read_array_header_2_0)
                    shape, _, dtype = read(member)
                out[name] = (tuple(shape), dtype)
            return out
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile) as err:
        raise NpzError(f"{path}: not an .npz file of plain arrays ({err})") from None


def read_npz(path: Path, *, max_member: int = MAX_MEMBER, max_total: int = MAX_TOTAL,
             names=None, max_ratio: float | None = None) -> dict:
    """The arrays of ``path`` by member name (without ``.npy``); only ``names`` if given.

    Raises :class:`NpzError` naming the file when it is not a zip of ``.npy`` members, a
    member is larger than ``max_member`` or all are larger than ``max_total`` (bytes,
    uncompressed, read from the zip's directory before loading), or a member holds objects.
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as z:
            infos = [i for i in z.infolist() if not i.is_dir()]
            bad = [i.filename for i in infos if not i.filename.endswith(".npy")]
            if bad:
                raise NpzError(f"{path}: member {bad[0]!r} is not an .npy array")
            wanted = [i for i in infos if names is None or i.filename[:-4] in names]
            big = [i for i in wanted if i.file_size > max_member]
            if big:
                raise NpzError(f"{path}: member {big[0].filename} holds {big[0].file_size} "
                               f"bytes, more than the {max_member} allowed")
            _check_ratio(path, wanted, max_ratio)
            total = sum(i.file_size for i in wanted)
            if total > max_total:
                raise NpzError(f"{path}: its arrays hold {total} bytes, more than the "
                               f"{max_total} allowed")
            out = {}
            for info in wanted:
                with z.open(info) as member:
                    out[info.filename[:-4]] = np.lib.format.read_array(member, allow_pickle=False)
            return out
    except NpzError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile) as err:
        raise NpzError(f"{path}: not an .npz file of plain arrays ({err})") from None


def write_npz(handle, arrays: dict) -> None:
    """Write ``arrays`` (name -> array) as an uncompressed ``.npz`` into the binary file
    ``handle``, members in the order given, each with the same fixed timestamp."""
    with zipfile.ZipFile(handle, "w", compression=zipfile.ZIP_STORED, allowZip64=True) as z:
        for name, value in arrays.items():
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.asanyarray(value), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH)
            info.external_attr = 0o644 << 16
            z.writestr(info, buffer.getvalue())

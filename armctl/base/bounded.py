"""Reading the files people give armctl with limits: size, then nesting depth.

Every URDF, TOML, JSON and manifest armctl reads goes through here (``.npz`` files through
:mod:`armctl.base.npz`). :func:`read_bytes` reads at most ``limit`` bytes and refuses a
longer file, whatever it is (``/dev/zero``, a pipe, a huge file): the size is checked on the
bytes read, not on what the file system says. :func:`read_json` and :func:`read_toml` then
refuse a document nested deeper than :data:`MAX_DEPTH` levels (objects, arrays, tables),
before anything walks it. Each problem is a :class:`BoundedReadError` with one line that
names the file.

=============  ===========================  ==========================
file           size limit                   nesting limit
=============  ===========================  ==========================
URDF           :data:`MAX_URDF` (64 MiB)    :data:`MAX_DEPTH` elements
TOML profile   :data:`MAX_TOML` (1 MiB)     :data:`MAX_DEPTH`
JSON, manifest :data:`MAX_JSON` (256 MiB)   :data:`MAX_DEPTH`
=============  ===========================  ==========================
"""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["BoundedReadError", "read_bytes", "read_text", "read_json", "read_toml",
           "check_depth", "MAX_URDF", "MAX_TOML", "MAX_JSON", "MAX_DEPTH"]

MAX_URDF = 64 << 20
MAX_TOML = 1 << 20
MAX_JSON = 256 << 20
#: Deepest nesting of objects, arrays, tables or XML elements read (a real file has under 20).
MAX_DEPTH = 64


class BoundedReadError(ValueError):
    """A file larger, or nested deeper, than armctl reads (one-line message naming it)."""


def _size(count: int) -> str:
    return f"{count >> 20} MiB" if count >= 1 << 20 else f"{count} bytes"


def read_bytes(path: Path, limit: int) -> bytes:
    """The bytes of ``path``; :class:`BoundedReadError` if it holds more than ``limit``
    (read ``limit + 1`` bytes at most, so an endless file ends the read too). Other
    problems are the ``OSError`` of opening or reading."""
    with open(path, "rb") as handle:
        data = handle.read(limit + 1)
    if len(data) > limit:
        raise BoundedReadError(f"{path}: larger than the {_size(limit)} armctl reads from such "
                               "a file")
    return data


def read_text(path: Path, limit: int) -> str:
    """:func:`read_bytes` decoded as UTF-8 (a decoding error is a :class:`BoundedReadError`)."""
    data = read_bytes(path, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise BoundedReadError(f"{path}: not UTF-8 text ({err})") from None


def check_depth(value, limit: int = MAX_DEPTH, where: str = "the document") -> None:
    """:class:`BoundedReadError` if ``value`` (parsed JSON or TOML) nests dicts and lists
    more than ``limit`` levels deep (walked without recursion)."""
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        children = item.values() if isinstance(item, dict) else item if isinstance(item, list) \
            else None
        if children is None:
            continue
        if depth > limit:
            raise BoundedReadError(f"{where}: nested more than {limit} levels deep")
        stack.extend((child, depth + 1) for child in children)


def _parsed(parse, text: str, path: Path, depth: int):
    try:
        value = parse(text)
    except RecursionError:
        raise BoundedReadError(f"{path}: nested more than {depth} levels deep") from None
    check_depth(value, depth, str(path))
    return value


def read_json(path: Path, limit: int = MAX_JSON, depth: int = MAX_DEPTH):
    """The JSON value of ``path``, within ``limit`` bytes and ``depth`` levels; invalid JSON
    is a :class:`BoundedReadError` too."""
    try:
        text = read_bytes(path, limit).decode("utf-8")
        return _parsed(json.loads, text, path, depth)
    except (json.JSONDecodeError, UnicodeDecodeError) as err:  # JSON is UTF-8
        raise BoundedReadError(f"{path}: not valid JSON ({err})") from None


def read_toml(path: Path, limit: int = MAX_TOML, depth: int = MAX_DEPTH) -> dict:
    """The TOML table of ``path``, within ``limit`` bytes and ``depth`` levels (a syntax
    error is ``tomllib.TOMLDecodeError``, for the caller to word)."""
    import tomllib

    return _parsed(tomllib.loads, read_text(path, limit), path, depth)

"""Proof that armctl wrote a folder: a marker holding the SHA-256 of every file it wrote.

A study's ``--out`` folder carries :data:`MARKER`. Its first line names the format and the
tool, its second the SHA-256 of the lines after it, and each line after that one entry armctl
wrote: ``<sha256>  <size>  <path>`` for a file, ``-  dir  <path>`` for a folder (paths
relative to the folder, sorted). A folder is armctl's (:func:`foreign_entry` returns None)
only if the marker is in this format, its digest matches its lines, and every entry present
is listed with the same content. So a file added to the folder, a file changed since, a
hand-written marker of another format, or a marker without a list (as older versions wrote)
never vouches for anything: such a folder is refused, never emptied. The proof guards
against mistakes, not against someone who forges a marker on purpose (there is no secret key).
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["MARKER", "FORMAT", "write_marker", "foreign_entry", "marker_tool"]

#: File that marks a folder as armctl's output.
MARKER = ".armctl-output"
#: First word of a marker in this format.
FORMAT = "armctl-output/2"
_CHUNK = 1 << 20


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while chunk := handle.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def _entries(folder: Path) -> list[Path]:
    """Every file and folder under ``folder`` except the marker, sorted by relative path."""
    return sorted((p for p in folder.rglob("*") if p.relative_to(folder).as_posix() != MARKER),
                  key=lambda p: p.relative_to(folder).as_posix())


def _line(folder: Path, entry: Path) -> str:
    name = entry.relative_to(folder).as_posix()
    if entry.is_dir() and not entry.is_symlink():
        return f"-  dir  {name}"
    return f"{_sha256(entry)}  {entry.stat().st_size}  {name}"


def write_marker(folder: Path, tool: str) -> None:
    """Write :data:`MARKER` into ``folder``, vouching for everything it now holds."""
    folder = Path(folder)
    lines = [_line(folder, entry) for entry in _entries(folder)]
    body = "".join(f"{line}\n" for line in lines)
    digest = hashlib.sha256(body.encode()).hexdigest()
    temporary = folder / f"{MARKER}.tmp"  # a marker cut short never replaces a whole one
    temporary.write_text(f"{FORMAT} {tool}\nsha256 {digest}\n{body}")
    os.replace(temporary, folder / MARKER)


def marker_tool(folder: Path) -> str | None:
    """The tool named on the first line of ``folder``'s marker, or None without one."""
    marker = Path(folder) / MARKER
    if not marker.is_file() or marker.is_symlink():
        return None
    head = marker.read_text(errors="replace").partition("\n")[0]
    if not head.startswith(f"{FORMAT} "):
        return None
    return head[len(FORMAT) + 1:].strip() or None


def _listing(folder: Path) -> dict | None:
    """The marker's entries (path -> its line), or None unless it is in this format and its
    digest matches."""
    marker = folder / MARKER
    if not marker.is_file() or marker.is_symlink() or marker.stat().st_size > 64 << 20:
        return None
    text = marker.read_text(errors="replace")
    head, _, rest = text.partition("\n")
    seal, _, body = rest.partition("\n")
    if not head.startswith(f"{FORMAT} ") or not seal.startswith("sha256 "):
        return None
    if hashlib.sha256(body.encode()).hexdigest() != seal[len("sha256 "):]:
        return None
    listing = {}
    for line in body.splitlines():
        parts = line.split("  ", 2)
        if len(parts) != 3:
            return None
        listing[parts[2]] = line
    return listing


def foreign_entry(folder: Path) -> str | None:
    """What in ``folder`` armctl cannot prove it wrote, as a phrase (``"notes.txt, which
    armctl did not write"``), or None when everything is proven (an empty folder too)."""
    folder = Path(folder)
    try:
        entries = _entries(folder)
        listing = _listing(folder)
        if listing is None:
            if (folder / MARKER).exists():
                return (f"{MARKER}, a marker that does not prove armctl wrote the folder "
                        "(no signed list of its files)")
            return f"{entries[0].relative_to(folder).as_posix()}, which armctl did not write" \
                if entries else None
        for entry in entries:
            name = entry.relative_to(folder).as_posix()
            if name not in listing:
                return f"{name}, which armctl did not write"
            if _line(folder, entry) != listing[name]:
                return f"{name}, which has changed since armctl wrote it"
    except OSError as err:
        return f"entries it cannot read ({err.strerror or err})"
    return None

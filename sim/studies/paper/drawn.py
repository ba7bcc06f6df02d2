"""Which figures and animation of a results folder are current, and reusing them.

A drawing (the figures of one reading, or the Case I animation) is current when the digest
of everything it is drawn from equals the digest recorded when it was drawn, and each of its
files still has the SHA-256 recorded then. The digest is

    SHA-256( the drawing's kind and reading,
             the source of the modules that draw it and the versions of matplotlib, Pillow
             and NumPy,
             results.json's config and every run of that reading (canonical JSON),
             each controller's title and colour,
             the SHA-256 of every trajectory file it reads )

and the record is :data:`RECORD` in the folder, a JSON object ``{"format": FORMAT,
"drawings": {unit: {"inputs": digest, "files": {name: sha256}}}}`` (a unit is
``figures:<reading>`` or ``animation:<reading>``). A file is never trusted because it exists:
its bytes are read, hashed and compared, and only those bytes are written where they are
reused. A record that cannot be read, or of another format, vouches for nothing.
"""
from __future__ import annotations

import hashlib
import json
from importlib import metadata
from pathlib import Path

from armctl.base.bounded import BoundedReadError, read_bytes, read_json
from sim.core.outputs import atomic_write
from sim.core.saved_runs import trajectory_path

__all__ = ["RECORD", "FORMAT", "Drawings", "unit_name"]

#: The record of what was drawn from what, in the results folder
RECORD = ".armctl-drawn.json"
FORMAT = "armctl-drawn/1"
#: Largest figure or animation file reused (larger ones are drawn again)
_MAX_FILE = 256 << 20
_HERE = Path(__file__).resolve().parent
#: The modules whose code decides a drawing's pixels (relative to ``sim/``)
_DRAWING_CODE = ("studies/paper/figures.py", "studies/common/figures.py",
                 "animation/scene.py", "animation/writers.py", "studies/paper/drawn.py")
_PACKAGES = ("matplotlib", "pillow", "numpy")


def unit_name(kind: str, reading: str) -> str:
    """The record's key of a drawing: ``figures:<reading>`` or ``animation:<reading>``."""
    return f"{kind}:{reading}"


def _code_digest() -> str:
    digest = hashlib.sha256()
    for name in _DRAWING_CODE:
        digest.update(name.encode() + b"\0" + (_HERE.parent.parent / name).read_bytes() + b"\0")
    for package in _PACKAGES:
        digest.update(f"{package} {metadata.version(package)}\0".encode())
    return digest.hexdigest()


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _read_record(folder: Path) -> dict:
    """``{unit: {"inputs", "files"}}`` of ``folder``'s record, or {} when there is none or it
    is not one."""
    try:
        record = read_json(folder / RECORD)
    except (OSError, BoundedReadError):
        return {}
    if not isinstance(record, dict) or record.get("format") != FORMAT \
            or not isinstance(record.get("drawings"), dict):
        return {}
    return {unit: entry for unit, entry in record["drawings"].items()
            if isinstance(entry, dict) and isinstance(entry.get("inputs"), str)
            and isinstance(entry.get("files"), dict)}


class Drawings:
    """The drawings of ``results`` (the parsed ``out/results.json``) in the folder ``out``.

    :meth:`reuse` takes a drawing from ``previous`` (a folder of an earlier run; ``out``
    itself for ``armctl report``) when it is current, :meth:`drawn` records one just drawn,
    :meth:`write` writes the record into ``out``.
    """

    def __init__(self, out: Path, results: dict, previous: Path | None = None):
        from sim.controllers import color, title

        self.out, self.results = Path(out), results
        self.previous = None if previous is None else Path(previous)
        self._earlier = _read_record(self.previous) if self.previous is not None else {}
        self._now: dict = {}
        self._code = _code_digest()
        self._looks = {c: [title(c), color(c)] for c in results["config"].get("controllers", [])}
        self._files: dict[str, str] = {}

    def _trajectory(self, name: str) -> str:
        if name not in self._files:
            with open(trajectory_path(self.out, name), "rb") as handle:
                self._files[name] = hashlib.file_digest(handle, "sha256").hexdigest()
        return self._files[name]

    def inputs(self, kind: str, reading: str, runs: list[dict], settings: dict | None = None) -> str:
        """The digest of what the drawing ``kind`` of ``reading`` is drawn from: ``runs``
        are the runs it draws (their trajectory files are hashed), ``settings`` any other
        value that decides it (JSON)."""
        about = {"kind": kind, "reading": reading, "code": self._code, "looks": self._looks,
                 "settings": settings or {},
                 "config": self.results["config"], "runs": runs,
                 "files": [self._trajectory(r["trajectory"]) for r in runs if r.get("trajectory")]}
        return _sha256(json.dumps(about, sort_keys=True, allow_nan=True).encode())

    def reuse(self, unit: str, inputs: str) -> list[str] | None:
        """The file names of ``unit`` if ``previous`` holds it drawn from ``inputs``, each file
        with the bytes recorded (then written into ``out`` unless it is ``previous``);
        None if it must be drawn."""
        entry = self._earlier.get(unit)
        if self.previous is None or entry is None or entry["inputs"] != inputs:
            return None
        found = {}
        for name, sha in entry["files"].items():
            if not isinstance(name, str) or Path(name).name != name or name.startswith("."):
                return None
            try:
                data = read_bytes(self.previous / name, _MAX_FILE)
            except (OSError, BoundedReadError):
                return None
            if _sha256(data) != sha:
                return None
            found[name] = data
        if self.previous.resolve() != self.out.resolve():
            for name, data in found.items():
                atomic_write(self.out / name, lambda h, data=data: h.write(data))
        self._now[unit] = entry
        return list(found)

    def drawn(self, unit: str, inputs: str, names: list[str]) -> None:
        """Record that ``unit`` was drawn from ``inputs`` into the files ``names`` of ``out``."""
        files = {}
        for name in names:
            with open(self.out / name, "rb") as handle:
                files[name] = hashlib.file_digest(handle, "sha256").hexdigest()
        self._now[unit] = {"inputs": inputs, "files": files}

    def write(self) -> None:
        """Write the record of every drawing reused or drawn into ``out`` (unless it holds
        that record already)."""
        text = json.dumps({"format": FORMAT, "drawings": self._now}, indent=1, sort_keys=True)
        path = self.out / RECORD
        try:
            if path.read_text() == text + "\n":
                return
        except (OSError, UnicodeDecodeError):
            pass
        atomic_write(path, lambda h: h.write((text + "\n").encode()))

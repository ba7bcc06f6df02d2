"""A study's result that is its JSON: the spec it ran, the data of its file, its wall time."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from sim.core.outputs import plain, write_json

__all__ = ["StudyData"]


@dataclass
class StudyData:
    """``spec`` (what ran), ``data`` (the content of its JSON file :attr:`file_name`) and
    ``seconds`` (wall time, s). A study's result class names its file."""

    spec: object
    data: dict
    seconds: float
    file_name: ClassVar[str] = "results.json"

    def as_json(self) -> dict:
        """The file's content as it reads back (strict JSON: NaN as None, lists, string keys)."""
        return plain(self.data)

    def write(self, folder: Path) -> Path:
        """Write the file into ``folder`` (atomically); its path."""
        path = Path(folder) / self.file_name
        write_json(path, self.data)
        return path

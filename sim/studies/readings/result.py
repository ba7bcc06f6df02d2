"""The readings study's result: its ``results.json`` (see
:func:`sim.studies.readings.run.search_readings` for the keys)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sim.core.outputs import plain, write_json
from sim.studies.readings.spec import SearchSettings

__all__ = ["ReadingsResult", "RESULT_NAME"]

RESULT_NAME = "results.json"


@dataclass
class ReadingsResult:
    """A finished search: its ``spec``, the ``data`` of ``results.json`` and the wall time
    ``seconds`` (s)."""

    spec: SearchSettings
    data: dict
    seconds: float

    def as_json(self) -> dict:
        """``results.json`` as it reads back (strict JSON)."""
        return plain(self.data)

    def write(self, folder: Path) -> Path:
        """Write ``results.json`` into ``folder`` (atomically); its path."""
        path = Path(folder) / RESULT_NAME
        write_json(path, self.data)
        return path

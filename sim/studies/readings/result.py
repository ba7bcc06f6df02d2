"""The readings study's result: its ``results.json`` (see
:func:`sim.studies.readings.run.search_readings` for the keys)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from sim.studies.common.study_data import StudyData

__all__ = ["ReadingsResult", "RESULT_NAME"]

RESULT_NAME = "results.json"


@dataclass
class ReadingsResult(StudyData):
    """A finished search: its ``spec``, the ``data`` of ``results.json`` and the wall time
    ``seconds`` (s)."""

    file_name: ClassVar[str] = RESULT_NAME

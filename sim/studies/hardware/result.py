"""The hardware study's result: ``hardware.json``.

``hardware.json`` holds ``config`` (model, settings, profiles, sweeps, runs, units),
``holding_torque``, ``companions``, ``readings``, ``conditions`` (the ideal loop and each
profile), ``sweeps`` (one factor at a time), ``phi_sweep``, ``notes`` and ``errors`` (one line
per diverged run); see :func:`sim.studies.hardware.run.run_hardware_study`.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sim.core.outputs import plain, write_json
from sim.studies.hardware.spec import HardwareStudySpec

__all__ = ["HardwareResult", "RESULT_NAME"]

RESULT_NAME = "hardware.json"


@dataclass
class HardwareResult:
    """A finished hardware study: its ``spec``, the ``data`` of ``hardware.json`` and the
    wall time ``seconds`` (s)."""

    spec: HardwareStudySpec
    data: dict
    seconds: float

    def as_json(self) -> dict:
        """``hardware.json`` as it reads back (strict JSON: NaN as None, lists, string keys)."""
        return plain(self.data)

    def write(self, folder: Path) -> Path:
        """Write ``hardware.json`` into ``folder`` (atomically); its path."""
        path = Path(folder) / RESULT_NAME
        write_json(path, self.data)
        return path

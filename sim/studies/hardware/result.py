"""The hardware study's result: ``hardware.json``.

``hardware.json`` holds ``config`` (model, settings, profiles, sweeps, runs, units),
``holding_torque``, ``companions``, ``readings``, ``conditions`` (the ideal loop and each
profile), ``sweeps`` (one factor at a time), ``phi_sweep``, ``notes`` and ``errors`` (one line
per diverged run); see :func:`sim.studies.hardware.run.run_hardware_study`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from sim.studies.common.study_data import StudyData

__all__ = ["HardwareResult", "RESULT_NAME"]

RESULT_NAME = "hardware.json"


@dataclass
class HardwareResult(StudyData):
    """A finished hardware study: its ``spec``, the ``data`` of ``hardware.json`` and the
    wall time ``seconds`` (s)."""

    file_name: ClassVar[str] = RESULT_NAME

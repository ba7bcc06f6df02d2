"""The robustness study's result: ``robustness.json``, streamed from the records on disk.

``robustness.json`` holds ``config`` (the spec, the cases and laws, the scheduler, units),
``samples`` (every sample's inputs, drawn again from its index), ``runs`` (per law and
case, every sample's record), ``table`` (median and 5-95 % range per law and case),
``phi_sweep`` (if it ran) and ``seconds``. The per-sample records stay on disk until
:meth:`RobustnessResult.close` (``SampleRecords``), and the two long lists are written as
they are read (:class:`sim.core.outputs.StreamedList`), so memory is bounded for any number
of samples.
"""
from __future__ import annotations

import functools
import shutil
from dataclasses import asdict, dataclass
from pathlib import Path

from sim.core.outputs import StreamedList, write_json
from sim.studies.robustness.records import FIELDS, SampleRecords, record_bytes
from sim.studies.robustness.samples import sample_of
from sim.studies.robustness.spec import RobustnessSpec

__all__ = ["RobustnessResult", "UNITS", "projected_bytes", "RESULT_NAME"]

RESULT_NAME = "robustness.json"
#: Units of the measures in ``robustness.json``.
UNITS = {"mse": "rad^2", "eci": "N^2 m^2 s", "max_error": "rad", "tv_rate": "N m/s",
         "sign_change_rate": "1/s", "reversal_rate": "1/s"}
#: Upper bounds of the text robustness.json spends on one number (a float's repr, a comma,
#: a line break and the indentation) and on one key ("sign_change_rate": [ and its line).
_NUMBER_BYTES, _KEY_BYTES = 40, 32
#: The figures (an allowance, measured with the default laws and cases, issue 24): the box
#: plots, a fixed part and a part per joint (their panels), and the boundary-layer sweep's
_BOX_BYTES, _BOX_BYTES_PER_JOINT, _SWEEP_BYTES = 40_000, 20_000, 90_000


def projected_bytes(samples: int, n: int, n_parameters: int, runs: int, plots: bool = True,
                    sweep: bool = True) -> int:
    """What the study writes at most for ``samples`` samples of ``runs`` runs each on an
    ``n``-joint model: the per-sample records (scratch, removed at the end), robustness.json
    (every sample's inputs and every run's record) and, with ``plots``, the figures (the
    boundary-layer sweep's with ``sweep``)."""
    run_json = len(FIELDS) * (_KEY_BYTES + n * _NUMBER_BYTES) + 2 * _KEY_BYTES
    sample_json = (n_parameters + 4 * n + 2) * _NUMBER_BYTES + 4 * _KEY_BYTES
    figures = _BOX_BYTES + n * _BOX_BYTES_PER_JOINT + (_SWEEP_BYTES if sweep else 0) if plots else 0
    return samples * (runs * (record_bytes(n) + run_json) + sample_json) + figures


@dataclass
class RobustnessResult:
    """A finished robustness study.

    Attributes
    ----------
    spec : RobustnessSpec
        What ran (its ``controllers`` resolved).
    records : SampleRecords
        Every sample's record, on disk.
    table : list of dict
        Median and 5-95 % range per law and case (:func:`sim.studies.robustness.run.summary_row`).
    phi_sweep : dict or None
        The boundary-layer sweep (:func:`sim.studies.common.boundary_layer.phi_sweep`).
    scheduler : str
        Where it ran ("local threads" or the Dask scheduler's address).
    seconds : float
        Wall time of the Monte Carlo runs (s).
    """

    spec: RobustnessSpec
    records: SampleRecords
    table: list
    phi_sweep: dict | None
    scheduler: str
    seconds: float

    def as_json(self) -> dict:
        """The content of ``robustness.json`` (its long lists streamed)."""
        spec = self.spec
        config = {k: v for k, v in asdict(spec).items() if k not in ("cases", "controllers", "phis")}
        config["variant"] = config.pop("reading")  # the file's key for the reading
        if config["feedforward"] == "as-designed":  # the files of before keep their shape
            del config["feedforward"]
        if config["scenario_file"] is None:
            del config["scenario_file"]
        data = {"config": {**config, "cases": list(spec.cases), "controllers": list(spec.controllers),
                           "scheduler": self.scheduler, "max_error_from_s": spec.duration / 2,
                           "units": UNITS},
                "samples": StreamedList(spec.samples, lambda: (
                    sample_of(spec, i).as_dict() for i in range(spec.samples))),
                "runs": {ctl: {case: StreamedList(spec.samples, functools.partial(
                    self.records.summaries, ctl, case)) for case in spec.cases}
                    for ctl in spec.controllers},
                "table": self.table, "seconds": self.seconds}
        if self.phi_sweep is not None:
            data["phi_sweep"] = self.phi_sweep
        return data

    def write(self, folder: Path) -> Path:
        """Write ``robustness.json`` into ``folder`` (atomically); its path."""
        path = Path(folder) / RESULT_NAME
        write_json(path, self.as_json())
        return path

    def close(self) -> None:
        """Remove the per-sample records (after :meth:`write` and the figures)."""
        self.records.close()
        shutil.rmtree(self.records.folder, ignore_errors=True)

"""The paper study's result: ``results.json`` (config, runs, the paper's tables, claims,
distances to the paper, the gravity floor), beside the saved runs of
:mod:`sim.core.saved_runs` under ``trajectories/``."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from sim.core.saved_runs import trajectory_bytes
from sim.core.scenarios import cases_for
from sim.studies.common.gravity_floor import gravity_reference_eci
from sim.studies.common.runs import RunResult
from sim.studies.common.study_data import StudyData
from sim.studies.paper.claims import evaluate_claims
from sim.studies.paper.published import distance_to_paper, paper_tables

__all__ = ["PaperResult", "run_record", "study_results", "projected_bytes", "RESULT_NAME"]

RESULT_NAME = "results.json"
#: Why the paper's claims are not judged on another arm (results.json, the printed study)
CLAIMS_ELSEWHERE = ("the paper's claims are about its 2-link arm under its gains, so they are "
                    "judged on the paper's planar arms only; on this arm the tables compare the "
                    "laws")
#: Why the claims are not judged when the laws get a feedforward the paper's do not have
CLAIMS_FEEDFORWARD = ("the paper's claims are about its laws as written; with the feedforward "
                      "'{}' every law carries model terms the paper's do not, so the tables "
                      "compare the feedback laws and the claims are not judged")
#: Why the claims are not judged on a scenario file's cases
CLAIMS_SCENARIO = ("the paper's claims are about its Cases I-III; these cases come from the "
                   "scenario file {}, so the claims are not judged")
#: What the drawings take (measured on arm2 and on 5-7 joint arms, issue 24): the five
#: figures of one reading, a fixed part and a part per joint (its panels); a frame of the
#: Case I animation per controller drawn in it; a JSON and page allowance.
_FIGURE_BYTES, _FIGURE_BYTES_PER_JOINT = 200_000, 150_000
_FRAME_BYTES, _FRAMES_PER_S = 1_000, 20.0
_PAGE_BYTES = 150_000


@dataclass
class PaperResult(StudyData):
    """A finished paper study: its ``spec``, the ``data`` of ``results.json``
    (:func:`study_results`) and the wall time of its runs, ``seconds`` (s)."""

    file_name: ClassVar[str] = RESULT_NAME


def projected_bytes(spec, n: int, plots: bool = True) -> int:
    """What the study of ``spec`` writes on an ``n``-joint arm: every run's trajectory file
    (:func:`sim.core.saved_runs.trajectory_bytes`), results.json and report.html, and with
    ``plots`` the figures of every reading and the Case I animation, which the page embeds
    once more in base64 (4/3 of their bytes). A run that diverges writes less."""
    from sim.engine.backends import saved_counts

    samples, torques = saved_counts(0, spec.settings.steps, spec.save_every)
    total = spec.runs * trajectory_bytes(samples + 1, torques, n, not spec.hardware.is_ideal) + \
        _PAGE_BYTES
    if plots:
        drawn = len(spec.readings) * (_FIGURE_BYTES + n * _FIGURE_BYTES_PER_JOINT)
        if "I" in spec.cases:
            frames = int(spec.settings.duration * _FRAMES_PER_S) + 1
            drawn += frames * len(spec.controllers) * _FRAME_BYTES
        total += drawn + drawn * 4 // 3
    return total


def run_record(result: RunResult, trajectory: str | None) -> dict:
    """The ``runs[]`` entry of results.json for one run."""
    return {"case": result.case, "controller": result.controller, "variant": result.reading,
            "backend": result.backend, **result.metrics.record(), "trajectory": trajectory,
            "error": result.error}


def study_results(model, settings, readings, cases, controllers, records, backends, *,
                  hardware=None, save_every: int = 1, feedforward: str = "as-designed",
                  scenarios: dict | None = None, scenario_file: str | None = None) -> dict:
    """The whole ``results.json`` of a ``sim.compare`` run: config, runs, the paper's
    tables, claims, distances to the paper and the gravity energy along the references.

    The paper's tables, and distances to them, are given for the 2-link arm only.
    """
    import casadi as ca

    from sim.studies.common.preflight import law_designs

    two_links = model.n == 2
    primary = readings[0]
    if scenarios is None:
        scenarios = cases_for(model, sine_start=primary.sine_start)
    judged = model.is_paper_arm and feedforward == "as-designed" and scenario_file is None
    not_judged = (CLAIMS_ELSEWHERE if not model.is_paper_arm else
                  CLAIMS_SCENARIO.format(scenario_file) if scenario_file is not None else
                  None if judged else CLAIMS_FEEDFORWARD.format(feedforward))
    return {
        "config": {"model": model.name, "joints": model.n,
                   "parameters": dict(zip(model.parameter_names, model.p.tolist())),
                   "cases": cases, "controllers": controllers,
                   "variants": {v.name: v.description for v in readings},
                   "dt": settings.dt, "duration": settings.duration, "steps": settings.steps,
                   "divergence_bound": settings.divergence_bound,
                   "integrator": "RK4 at the control step, zero-order hold on u",
                   "hardware": {"source": "ideal" if hardware is None else hardware.source,
                                **({} if hardware is None else hardware.as_dict())},
                   "save_every": save_every,
                   **({} if feedforward == "as-designed" else {"feedforward": feedforward}),
                   **({} if model.is_paper_arm else {"designs": law_designs(
                       model, controllers, primary, settings, hardware)}),
                   **({} if scenario_file is None else {
                       "scenario_file": str(scenario_file),
                       "case_descriptions": {c: scenarios[c].description for c in cases}}),
                   "backend": backends,
                   "versions": {"casadi": ca.__version__, "numpy": np.__version__},
                   "units": {"time": "s", "angle": "rad", "mse": "rad^2", "eci": "N^2 m^2 s",
                             "overshoot": "%", "undershoot": "%"}},
        "runs": records,
        "paper": paper_tables() if two_links and scenario_file is None else None,
        "claims": [c for v in readings
                   for c in evaluate_claims(records, v.name, horizon=settings.duration, dt=settings.dt)]
        if judged else [],
        "closest_reading": {ctl: {v.name: distance_to_paper(records, ctl, v.name, dt=settings.dt,
                                                            horizon=settings.duration)
                                  for v in readings}
                            for ctl in controllers} if two_links and scenario_file is None else {},
        **({} if judged else {"claims_not_evaluated": not_judged}),
        "gravity_reference_eci": {primary.name: {c: gravity_reference_eci(model, scenarios[c], settings)
                                                 for c in cases}},
    }



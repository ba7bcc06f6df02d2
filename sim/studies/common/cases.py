"""The cases a study runs: the paper's (or their analogues fitted to the arm), or a scenario
file's (:mod:`sim.core.scenario_file`)."""
from __future__ import annotations

from sim.core.scenarios import Scenario, cases_for

__all__ = ["study_cases", "needs_stream"]


def study_cases(model, sine_start: float | None = None, scenario_file=None,
                duration: float | None = None) -> dict[str, Scenario]:
    """``{name: Scenario}``: the cases of ``scenario_file`` (read for ``model``, checked over
    ``duration`` s) if one is given, else :func:`~sim.core.scenarios.cases_for` with the
    reading's ``sine_start`` (rad; the paper's pi/2 if None)."""
    if scenario_file is not None:
        from sim.core.scenario_file import load_scenarios

        return load_scenarios(scenario_file, model, duration=duration).cases
    return cases_for(model) if sine_start is None else cases_for(model, sine_start=sine_start)


def needs_stream(scenarios) -> bool:
    """Whether any of ``scenarios`` holds a reference the engine must be given as samples
    (``Scenario.streamed``: via points, recordings)."""
    return any(getattr(s, "streamed", False) for s in scenarios)

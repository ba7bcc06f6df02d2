"""The measures accumulated inside the compiled loop (sim.engine.online_metrics) equal the
NumPy reference definitions of sim.core.metrics on the kept trajectory of the same run.

Sums run sequentially in the loop and pairwise in NumPy, so MSE, ECI and the chattering rates
agree to rounding (relative 1e-12); step times come from sample indices and agree exactly;
the steady-state error is a mean of a difference and agrees to 1e-12 of the step height.
"""
import dataclasses

import numpy as np
import pytest

from sim.core.metrics import measure
from sim.core.scenarios import LinkReference, paper_cases
from sim.engine import simulator as simulator_module
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller

PAPER = resolve_reading("paper")
SETTINGS = SimulationSettings(dt=1e-3, duration=2.0)


def _assert_same(online, reference):
    assert online.status == reference.status
    np.testing.assert_allclose(online.mse, reference.mse, rtol=1e-12, atol=0)
    np.testing.assert_allclose(online.eci, reference.eci, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(online.max_error, reference.max_error)
    for name, values in reference.chattering.items():
        np.testing.assert_allclose(online.chattering[name], values, rtol=1e-12, atol=0, err_msg=name)
    assert online.step.keys() == reference.step.keys()
    for link, want in reference.step.items():
        got = online.step[link]
        for field in ("rise_time", "settling_time", "overshoot", "undershoot"):
            np.testing.assert_allclose(getattr(got, field), getattr(want, field), rtol=1e-12,
                                       atol=1e-12, err_msg=f"{link} {field}")
        np.testing.assert_allclose(got.steady_state_error, want.steady_state_error, atol=1e-12)


@pytest.mark.parametrize("controller", ["ismc", "oismc", "lqrt"])
@pytest.mark.parametrize("case", ["I", "II", "III"])
def test_online_measures_equal_the_numpy_reference(arm2, controller, case, tmp_path):
    scenario = paper_cases(arm2.n)[case]
    sim = Simulator(arm2, design_controller(controller, arm2, PAPER), SETTINGS, cache=tmp_path)
    traj = sim.simulate(scenario.x0, reference_input(scenario))
    reference = measure(traj, scenario, with_chattering=True,
                        max_error_from=SETTINGS.duration / 2)
    _assert_same(traj.metrics, reference)


def test_a_link_held_at_its_start_has_no_step_characteristics(arm2, tmp_path):
    """A constant reference equal to the start angle is a hold, not a step: both paths leave
    it out of ``step`` (no division by a zero step height)."""
    case = paper_cases(arm2.n)["I"]
    held = dataclasses.replace(case, references=(case.references[0],
                                                 LinkReference(offset=case.q0[1])))
    assert held.step_links == [0]
    sim = Simulator(arm2, design_controller("ismc", arm2, PAPER), SETTINGS, cache=tmp_path)
    traj = sim.simulate(held.x0, reference_input(held))
    reference = measure(traj, held, with_chattering=True, max_error_from=1.0)
    assert list(traj.metrics.step) == ["link1"]
    _assert_same(traj.metrics, reference)


def test_measures_do_not_depend_on_the_chunk_length(arm2, tmp_path, monkeypatch):
    scenario = paper_cases(arm2.n)["II"]
    sim = Simulator(arm2, design_controller("ismc", arm2, PAPER), SETTINGS, cache=tmp_path)
    whole = sim.simulate(scenario.x0, reference_input(scenario), record=False).metrics
    monkeypatch.setattr(simulator_module, "CHUNK_STEPS", 7)
    chunked = sim.simulate(scenario.x0, reference_input(scenario), record=False).metrics
    np.testing.assert_array_equal(chunked.mse, whole.mse)
    np.testing.assert_array_equal(chunked.eci, whole.eci)
    assert {k: v.as_dict() for k, v in chunked.step.items()} == \
        {k: v.as_dict() for k, v in whole.step.items()}
    for name in whole.chattering:
        np.testing.assert_array_equal(chunked.chattering[name], whole.chattering[name])

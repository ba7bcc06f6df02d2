"""The reference stream (LoopOptions.reference_stream): any reference, given as samples.

A loop built with ``reference_stream`` takes ``[q_r, dq_r, ddq_r]`` at each step's RK4 stage
times from the per-step input ``w`` and at t = 0 from ``r0``. Fed the paper's sines and
steps, it must reproduce the loop that evaluates them itself (the same expressions at the same
times: equal to the last bit or within a few ulps), through every backend and the batch path;
and it reads its input chunk by chunk, whatever the horizon.
"""
import numpy as np
import pytest

from sim.core.scenarios import paper_cases
from sim.engine.batch import run_batch
from sim.engine.hardware import load_profile, profile_path
from sim.engine.layout import REFERENCE, exogenous_layout, reference_flags
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import CHUNK_STEPS, Simulator
from sim.studies.common.runs import design_controller


class SampledCase:
    """A paper case whose sines and steps are handed to the engine as samples."""

    streamed = True

    def __init__(self, case, calls=None):
        self.case, self.references, self.name, self.x0 = case, case.references, case.name, case.x0
        self.calls = calls

    def sample(self, t):
        t = np.asarray(t, dtype=float)
        if self.calls is not None:
            self.calls.append(t.size)
        q, dq, ddq = [], [], []
        for r in self.references:
            arg = r.omega * t + r.phase
            q.append(r.offset + r.amplitude * np.sin(arg) if r.amplitude else np.full(t.shape, r.offset))
            dq.append(r.amplitude * r.omega * np.cos(arg))
            ddq.append(-r.amplitude * r.omega ** 2 * np.sin(arg))
        return np.column_stack(q), np.column_stack(dq), np.column_stack(ddq)


def _close(a, b):
    scale = np.maximum(np.abs(a).max(axis=0), 1.0)
    assert (np.abs(a - b) <= 4e-15 * scale).all()


@pytest.mark.parametrize("profile", [None, "lab_2dof"])
@pytest.mark.parametrize("law", ["ismc", "oismc", "lqrt"])
def test_streamed_sines_and_steps_reproduce_the_loop_that_evaluates_them(arm2, profile, law,
                                                                        tmp_path):
    hardware = None if profile is None else load_profile(profile_path(profile))
    ctl = design_controller(law, arm2)
    settings = SimulationSettings(dt=1e-3, duration=1.5)
    plain = Simulator(arm2, ctl, settings, hardware=hardware, cache=tmp_path)
    streamed = Simulator(arm2, ctl, settings, hardware=hardware, cache=tmp_path,
                         reference_stream=True)
    assert streamed.backend == plain.backend
    for case in paper_cases().values():
        a, b = plain.simulate(case.x0, case), streamed.simulate(case.x0, SampledCase(case))
        _close(a.x, b.x)
        _close(a.u, b.u)
        np.testing.assert_allclose(b.metrics.mse, a.metrics.mse, rtol=1e-13)
        assert b.metrics.step.keys() == a.metrics.step.keys()
        for link in a.metrics.step:
            np.testing.assert_equal(b.metrics.step[link].settling_time,
                                    a.metrics.step[link].settling_time)


def test_the_virtual_machine_streams_alike(arm2):
    ctl = design_controller("ismc", arm2)
    settings = SimulationSettings(dt=1e-3, duration=0.3)
    case = paper_cases()["II"]
    a = Simulator(arm2, ctl, settings, mode="vm").simulate(case.x0, case)
    b = Simulator(arm2, ctl, settings, mode="vm", reference_stream=True).simulate(
        case.x0, SampledCase(case))
    _close(a.x, b.x)


def test_exogenous_rows_come_first_and_the_batch_path_streams_per_run(arm2, tmp_path):
    ctl = design_controller("oismc", arm2)
    settings = SimulationSettings(dt=1e-3, duration=0.5)
    kw = dict(exogenous=True, cache=tmp_path)
    plain, streamed = (Simulator(arm2, ctl, settings, reference_stream=s, **kw) for s in (False, True))
    assert streamed.layout.port("w").rows == exogenous_layout(2, True, True).size == 18
    rng = np.random.default_rng(0)
    w = 1e-3 * rng.standard_normal((settings.steps, 6))
    cases = list(paper_cases().values())
    expected = [plain.simulate(c.x0, c, w=w, record=False).metrics.mse for c in cases]
    runs = [streamed.prepare(c.x0, SampledCase(c)) for c in cases]
    got = run_batch(streamed, runs, [streamed.stream(SampledCase(c), w) for c in cases])
    for e, g in zip(expected, got):
        np.testing.assert_allclose(g.mse, e, rtol=1e-12)


def test_the_stream_is_read_a_chunk_at_a_time(arm2, tmp_path):
    ctl = design_controller("lqrt", arm2)
    settings = SimulationSettings(dt=1e-4, duration=2 * CHUNK_STEPS * 1e-4 + 0.05)
    calls = []
    case = paper_cases()["I"]
    Simulator(arm2, ctl, settings, cache=tmp_path, reference_stream=True).simulate(
        case.x0, SampledCase(case, calls), record=False)
    assert max(calls) <= CHUNK_STEPS and sum(calls) == 2 * settings.steps + 1


def test_a_streamed_scenario_needs_a_streaming_loop_and_back(arm2, tmp_path):
    ctl = design_controller("ismc", arm2)
    settings = SimulationSettings(dt=1e-3, duration=0.1)
    case = paper_cases()["I"]
    with pytest.raises(ValueError, match="reference_stream=True"):
        Simulator(arm2, ctl, settings, cache=tmp_path).simulate(case.x0, SampledCase(case))
    with pytest.raises(ValueError, match="must be a Scenario"):
        Simulator(arm2, ctl, settings, cache=tmp_path, reference_stream=True).simulate(
            case.x0, np.zeros(8))


def test_reference_flags_mark_the_steps_for_the_measures():
    r = reference_flags({1: 0.5}, 3)
    np.testing.assert_array_equal(REFERENCE.values(r, "amplitude"), [1.0, 0.0, 1.0])
    np.testing.assert_array_equal(REFERENCE.values(r, "offset"), [0.0, 0.5, 0.0])

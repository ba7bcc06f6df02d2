"""The lean hand-written C of the 2-link arm (bench/c/lean_arm2.c) computes the engine's closed
loop: every law, every case of the paper, and a plant that differs from the law's model (a
payload), to the tolerance bench.lean_c states (it is not the engine's operation order, so
not bit for bit)."""
import numpy as np
import pytest

from bench.baselines.laws import law_from_controller
from bench.lean_c import TOLERANCE, LeanLoop, agreement, lean_run_like
from sim.core.scenarios import paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.runs import design_controller


@pytest.fixture(scope="module")
def lean():
    with LeanLoop(("-O2",)) as loop:
        yield loop


@pytest.mark.parametrize("name", ["ismc", "lqrt", "oismc"])
def test_lean_c_matches_the_engine(arm2, tmp_path, lean, name):
    settings = SimulationSettings(dt=1e-4, duration=0.2)
    ctl = design_controller(name, arm2)
    sim = Simulator(arm2, ctl, settings, cache=tmp_path)
    law = law_from_controller(ctl, arm2)
    heavier = np.array(arm2.p, dtype=float)
    heavier[4] = 0.25                       # a payload the law's model does not have
    for case in paper_cases().values():
        for p in (None, heavier):
            inputs = sim.prepare(case.x0, reference_input(case), p=p)
            engine = sim.run(inputs)
            c = lean_run_like(lean, law, sim, inputs, record=True)
            got = agreement(engine, c, settings.dt)
            assert got["within_tolerance"], (name, case.name, got)
            # the run moved: the comparison is not of two states at rest
            assert np.ptp(engine.x[:, 0]) > 1e-3
            assert got["max_abs_dq_rad"] <= TOLERANCE["q_rad"]


def test_lean_c_rejects_bad_arguments(lean):
    with pytest.raises(ValueError, match="x0"):
        lean.run(0, np.zeros(3), np.ones(6), np.ones(6), np.zeros(8), np.zeros(6), 10, 1e-4)
    with pytest.raises(ValueError, match="rejected"):
        lean.run(5, np.zeros(4), np.ones(6), np.ones(6), np.zeros(8), np.zeros(6), 10, 1e-4)

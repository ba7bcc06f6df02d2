"""Computed torque: gains from the bandwidth, the law, its closed form, the engine."""
import numpy as np
import pytest

from sim.controllers.computed_torque import (
    ComputedTorqueSettings,
    design_computed_torque,
)
from sim.core.linearisation import operating_point_model
from sim.core.scenarios import STEP_HEIGHT, paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from tests.conftest import appendix_i_numpy, evaluate_law
from tests.controllers.numpy_loop import closed_loop

X = np.array([0.3, -0.4, 0.5, -0.2])
Q_R, DQ_R, DDQ_R = np.array([0.7854, 0.2]), np.array([0.0, 0.1]), np.array([0.0, -0.3])


def _design(model, **settings):
    return design_computed_torque(ComputedTorqueSettings(**settings), model,
                                  operating_point_model(model))


def _numpy_law(p, wn, zeta):
    def law(x, xi, ref):
        q, dq = x[:2], x[2:]
        M, V, G = appendix_i_numpy(q, dq, p)
        return M @ (ref[2] + 2 * zeta * wn * (ref[1] - dq) + wn ** 2 * (ref[0] - q)) + V + G
    return law


def test_gains_from_bandwidth_and_damping(model):
    ctl = _design(model, bandwidth=7.0, damping=0.6)
    np.testing.assert_array_equal(ctl.gains["kp"], np.full((model.n, 1), 49.0))
    np.testing.assert_allclose(ctl.gains["kd"], np.full((model.n, 1), 8.4), rtol=1e-15)
    assert ctl.n_states == 0
    defaults = _design(model)
    np.testing.assert_array_equal(defaults.gains["kp"], np.full((model.n, 1), 100.0))
    np.testing.assert_array_equal(defaults.gains["kd"], np.full((model.n, 1), 20.0))


def test_law_at_a_hand_computed_state(arm2):
    ctl = _design(arm2, bandwidth=7.0, damping=0.6)
    u, dxi, xi0 = evaluate_law(ctl, X, np.zeros(0), Q_R, DQ_R, DDQ_R)
    np.testing.assert_allclose(u, _numpy_law(arm2.p, 7.0, 0.6)(X, None, (Q_R, DQ_R, DDQ_R)),
                               rtol=1e-12)
    assert dxi.size == 0 and xi0.size == 0


def _error_run(arm2, ctl, dt):
    case = paper_cases()["I"]  # both joints step to 0.7854 rad from rest at 0
    traj = Simulator(arm2, ctl, SimulationSettings(dt=dt, duration=1.0), mode="vm").simulate(
        case.x0, reference_input(case))
    return traj.t, STEP_HEIGHT - traj.q


def test_critically_damped_error_follows_the_closed_form(arm2):
    """On the exact model, zeta = 1, a constant reference and e(0) = e0 from rest:
    e(t) = e0 (1 + wn t) exp(-wn t) on each joint.

    RK4's own error is O((wn dt)^4), about 1e-12 here; what separates the run from the
    closed form is the zero-order hold, the torque held over each step: to first order half a
    step of delay, a deviation ``tau e0 wn s^2 (s/6 - 1) exp(-s)`` (s = wn t, tau = dt/2) of
    at most 0.19 wn dt e0 for held accelerations, and 0.21 measured with held torques. So the
    error at the study's step is bounded by 0.25 wn dt e0, and it is first order: from the
    steps dt and dt/2, Richardson's ``2 e(dt/2) - e(dt)`` removes that term and meets the
    closed form to second order, ``0.1 (wn dt)^2 e0`` (0.03 measured).
    """
    wn, e0 = 10.0, STEP_HEIGHT
    ctl = _design(arm2, bandwidth=wn, damping=1.0)
    t, e = _error_run(arm2, ctl, 1e-4)
    exact = e0 * (1 + wn * t) * np.exp(-wn * t)
    assert np.abs(e - exact[:, None]).max() <= 0.25 * wn * 1e-4 * e0
    dt = 1e-3
    t, coarse = _error_run(arm2, ctl, dt)
    _, fine = _error_run(arm2, ctl, dt / 2)
    exact = e0 * (1 + wn * t) * np.exp(-wn * t)
    assert np.abs(coarse - exact[:, None]).max() > 0.1 * wn * dt * e0  # the hold's term is there
    extrapolated = 2 * fine[::2] - coarse
    assert np.abs(extrapolated - exact[:, None]).max() <= 0.1 * (wn * dt) ** 2 * e0


def test_closed_form_fails_for_other_damping(arm2):
    """The closed form is zeta = 1's: at zeta = 0.5 the run leaves it by far more than the hold."""
    wn, e0 = 10.0, STEP_HEIGHT
    t, e = _error_run(arm2, _design(arm2, bandwidth=wn, damping=0.5), 1e-4)
    exact = e0 * (1 + wn * t) * np.exp(-wn * t)
    assert np.abs(e - exact[:, None]).max() > 100 * 0.25 * wn * 1e-4 * e0


@pytest.mark.parametrize("case, dt, duration", [("I", 1e-3, 0.5), ("II", 1e-3, 0.5),
                                                ("III", 1e-4, 0.1)])
def test_engine_equals_an_independent_numpy_loop(arm2, tmp_path, case, dt, duration):
    """The compiled loop against NumPy's RK4 with a zero-order hold on Appendix I's arm,
    with the law written again in NumPy: agreement to 1e-9 of each state's range (rounding
    is about 1e-15)."""
    ctl = _design(arm2, bandwidth=12.0, damping=0.8)
    settings = SimulationSettings(dt=dt, duration=duration)
    scenario = paper_cases()[case]
    traj = Simulator(arm2, ctl, settings, cache=tmp_path).simulate(scenario.x0,
                                                                  reference_input(scenario))
    assert traj.status.completed
    x, _ = closed_loop(arm2.p, _numpy_law(arm2.p, 12.0, 0.8), lambda x, xi, ref: np.zeros(0),
                       scenario.x0, np.zeros(0), scenario, dt, settings.steps)
    scale = np.abs(x).max(axis=0)
    assert (np.abs(traj.x - x) <= 1e-9 * scale).all()


def test_compiled_equals_virtual_machine(arm2, tmp_path):
    ctl = _design(arm2)
    settings = SimulationSettings(duration=1.0)
    case = paper_cases()["III"]
    compiled = Simulator(arm2, ctl, settings, cache=tmp_path)
    assert compiled.backend == "compiled"
    a = compiled.simulate(case.x0, reference_input(case))
    b = Simulator(arm2, ctl, settings, mode="vm").simulate(case.x0, reference_input(case))
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-12)


@pytest.mark.parametrize("field, value", [("bandwidth", 0.0), ("damping", -1.0),
                                          ("bandwidth", float("nan")), ("damping", float("inf"))])
def test_settings_reject_bad_values(field, value):
    with pytest.raises(ValueError, match=f"{field} = "):
        ComputedTorqueSettings(**{field: value})

"""Step characteristics, MSE and ECI on analytic signals against closed forms and control.step_info."""
import math

import control
import numpy as np
import pytest

from sim.core.metrics import eci, mse, step_characteristics

DT = 1e-4
T = np.arange(0, 10 + DT / 2, DT)


def test_first_order_step():
    tau = 0.5
    y = 1 - np.exp(-T / tau)
    m = step_characteristics(T, y, target=1.0)
    assert m.rise_time == pytest.approx(tau * math.log(9), abs=DT)
    assert m.settling_time == pytest.approx(tau * math.log(50), abs=DT)
    assert m.overshoot == 0 and m.undershoot == 0
    assert m.steady_state_error == pytest.approx(0, abs=1e-8)


@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.7])
def test_second_order_overshoot(zeta):
    wn = 4.0
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)
    y = 1 - np.exp(-zeta * wn * T) * np.sin(wd * T + phi) / math.sqrt(1 - zeta**2)
    m = step_characteristics(T, y, target=1.0)
    assert m.overshoot == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), abs=1e-3)
    # the 2 % envelope bound: settling no later than ln(50 / sqrt(1 - zeta^2)) / (zeta wn)
    assert m.settling_time <= math.log(50 / math.sqrt(1 - zeta**2)) / (zeta * wn) + DT


def test_agrees_with_control_step_info_including_undershoot():
    sys = control.tf([-1, 2], [1, 2, 2])  # non-minimum phase: undershoot and overshoot
    t, y = control.step_response(sys, T)
    target = 1.0  # dc gain
    ours = step_characteristics(t, y, target=target)
    ref = control.step_info(y, t, final_output=target)
    assert ours.rise_time == pytest.approx(ref["RiseTime"], abs=DT)
    assert ours.settling_time == pytest.approx(ref["SettlingTime"], abs=DT)
    assert ours.overshoot == pytest.approx(ref["Overshoot"], rel=1e-9)
    assert ours.undershoot == pytest.approx(ref["Undershoot"], rel=1e-9)
    assert ours.undershoot > 0


def test_step_from_nonzero_start_and_unreached_target():
    y = 0.2 + 0.3 * (1 - np.exp(-T))  # from 0.2 towards 0.5, target 1.0: never reaches 90 %
    m = step_characteristics(T, y, target=1.0, y0=0.2)
    assert math.isnan(m.rise_time) and math.isnan(m.settling_time)
    assert m.as_dict()["rise_time"] is None
    assert m.steady_state_error == pytest.approx(0.5, abs=1e-3)


def test_mse_is_mean_square_over_all_samples():
    e = np.column_stack([np.ones(5), np.arange(5.0)])
    np.testing.assert_allclose(mse(e), [1.0, (0 + 1 + 4 + 9 + 16) / 5])


def test_eci_is_integral_of_held_u_squared():
    u = np.column_stack([np.full(1000, 2.0), np.linspace(0, 1, 1000, endpoint=False)])
    dt = 1e-3
    np.testing.assert_allclose(eci(u, dt), [4.0, np.sum(u[:, 1] ** 2) * dt])
    assert eci(u, dt)[1] == pytest.approx(1 / 3, abs=1e-3)  # int_0^1 t^2 dt

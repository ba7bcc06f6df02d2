"""Property-based checks (Hypothesis, derandomised so every run sees the same examples)."""
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sim.core.metrics import step_characteristics
from sim.core.model import load_model

ARM2 = load_model("arm2")
angle = st.floats(-10.0, 10.0, allow_nan=False)
rate = st.floats(-20.0, 20.0, allow_nan=False)
scale = st.floats(0.5, 2.0)


@settings(derandomize=True, max_examples=60, deadline=None)
@given(q1=angle, q2=angle, dq1=rate, dq2=rate, mass_scale=scale, length_scale=scale)
def test_inertia_and_coriolis_structure(q1, q2, dq1, dq2, mass_scale, length_scale):
    """For any state and any rod masses and lengths: M is SPD and q̇ᵀ(Ṁ - 2C)q̇ = 0."""
    p = ARM2.p * np.array([mass_scale, mass_scale, length_scale, length_scale, 1, 1])
    m = ARM2.with_parameters(p)
    q, dq = np.array([q1, q2]), np.array([dq1, dq2])
    M = m.M(q)
    assert np.linalg.eigvalsh(M).min() > 0
    h = 1e-6
    Mdot = (m.M(q + h * dq) - m.M(q - h * dq)) / (2 * h)
    power = dq @ (Mdot - 2 * m.C(q, dq)) @ dq
    assert abs(power) <= 1e-6 * max(1.0, np.abs(Mdot).max()) * (1 + dq @ dq)


@settings(derandomize=True, max_examples=40, deadline=None)
@given(tau=st.floats(0.05, 2.0), height=st.floats(-3.0, 3.0).filter(lambda v: abs(v) > 1e-3),
       start=st.floats(-1.0, 1.0))
def test_first_order_step_closed_form_any_height_and_start(tau, height, start):
    dt = 1e-3
    t = np.arange(0, 20 * tau + dt / 2, dt)
    y = start + height * (1 - np.exp(-t / tau))
    m = step_characteristics(t, y, target=start + height, y0=start)
    assert abs(m.rise_time - tau * np.log(9)) <= 2 * dt
    assert abs(m.settling_time - tau * np.log(50)) <= 2 * dt
    assert m.overshoot == 0 and m.undershoot == 0

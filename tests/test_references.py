"""The reference kinds against their closed forms: sine/step, minimum-jerk and quintic via
points, recorded cubic splines; and Scenario's sampling of any mix of them."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim.core.references import JointReference, Recorded, ViaPoints
from sim.core.scenarios import LinkReference, Scenario, paper_cases

T = np.linspace(-1.0, 12.0, 1301)


def test_every_kind_answers_the_protocol():
    kinds = [LinkReference(offset=0.3), ViaPoints((0, 1), (0, 1)),
             Recorded(np.arange(5.0), np.arange(5.0) ** 2)]
    for ref in kinds:
        assert isinstance(ref, JointReference)
        q, dq, ddq = ref.sample(np.zeros((2, 3)))
        assert q.shape == dq.shape == ddq.shape == (2, 3)
        np.testing.assert_array_equal(ref.evaluate(np.ones(4)), ref.sample(np.ones(4))[0])
    assert [r.is_step for r in kinds] == [True, False, False]


def test_sine_rates_are_the_analytic_derivatives():
    a, w, phi, c = 0.7, 1.3, 0.4, -0.2
    q, dq, ddq = LinkReference(offset=c, amplitude=a, omega=w, phase=phi).sample(T)
    np.testing.assert_allclose(q, c + a * np.sin(w * T + phi), rtol=0, atol=1e-15)
    np.testing.assert_allclose(dq, a * w * np.cos(w * T + phi), rtol=0, atol=1e-15)
    np.testing.assert_allclose(ddq, -a * w**2 * np.sin(w * T + phi), rtol=0, atol=1e-15)


def test_a_step_is_constant_with_zero_rates():
    q, dq, ddq = LinkReference(offset=0.7854).sample(T)
    assert np.all(q == 0.7854) and not dq.any() and not ddq.any()


def test_minimum_jerk_rests_at_every_via_point_and_halves_each_move():
    times, positions = (0.5, 2.0, 3.0, 6.0), (0.1, 0.9, -0.3, -0.3)
    ref = ViaPoints(times, positions, "minimum-jerk")
    q, dq, ddq = ref.sample(np.array(times))
    np.testing.assert_allclose(q, positions, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dq, 0, atol=1e-15)
    np.testing.assert_allclose(ddq, 0, atol=1e-13)
    mid = (np.array(times[1:]) + np.array(times[:-1])) / 2
    q, dq, ddq = ref.sample(mid)
    rise, span = np.diff(positions), np.diff(times)
    np.testing.assert_allclose(q, (np.array(positions[1:]) + positions[:-1]) / 2, atol=1e-15)
    np.testing.assert_allclose(dq, 1.875 * rise / span, rtol=1e-14)  # the peak rate, 15/8
    np.testing.assert_allclose(ddq, 0, atol=1e-13)


def test_minimum_jerk_is_the_closed_form_and_its_derivatives_agree():
    ref = ViaPoints((0.0, 2.0), (0.2, 1.0))
    t = np.linspace(0, 2, 201)
    s = t / 2
    q, dq, ddq = ref.sample(t)
    np.testing.assert_allclose(q, 0.2 + 0.8 * (10 * s**3 - 15 * s**4 + 6 * s**5), atol=1e-15)
    h = 1e-6
    qp, dqp, _ = ref.sample(t[1:-1] + h)
    qm, dqm, _ = ref.sample(t[1:-1] - h)
    np.testing.assert_allclose((qp - qm) / (2 * h), dq[1:-1], atol=1e-8)
    np.testing.assert_allclose((dqp - dqm) / (2 * h), ddq[1:-1], atol=1e-7)


def test_via_points_hold_the_end_positions_outside_their_times():
    for shape in ("minimum-jerk", "quintic"):
        ref = ViaPoints((1.0, 2.0, 4.0), (0.3, -0.2, 0.6), shape)
        q, dq, ddq = ref.sample(np.array([0.0, 0.5, 1.0, 4.0, 5.0, 1e9]))
        np.testing.assert_allclose(q, [0.3, 0.3, 0.3, 0.6, 0.6, 0.6], atol=1e-15)
        assert not dq.any() and not ddq.any()


def test_the_quintic_spline_passes_through_the_points_and_starts_and_ends_at_rest():
    times, positions = (0.0, 1.0, 2.5, 4.0, 6.0), (0.0, 0.6, 0.2, -0.4, 0.1)
    ref = ViaPoints(times, positions, "quintic")
    q, dq, ddq = ref.sample(np.array(times))
    np.testing.assert_allclose(q, positions, rtol=0, atol=1e-14)
    np.testing.assert_allclose(dq[[0, -1]], 0, atol=1e-13)
    np.testing.assert_allclose(ddq[[0, -1]], 0, atol=1e-12)
    assert np.all(np.abs(dq[1:-1]) > 1e-3)  # it does not stop at the inner points
    # C^2 (indeed C^4) across the inner knots: both sides agree
    for knot in times[1:-1]:
        left, right = ref.sample(np.array([knot - 1e-9])), ref.sample(np.array([knot + 1e-9]))
        for a, b in zip(left, right):
            np.testing.assert_allclose(a, b, atol=1e-6)


def test_two_quintic_points_are_the_minimum_jerk_move():
    """With two points the quintic with zero end rates is unique: the rest-to-rest one."""
    t = np.linspace(0, 3, 301)
    for a, b in zip(ViaPoints((0, 3), (0.1, 0.8), "quintic").sample(t),
                    ViaPoints((0, 3), (0.1, 0.8), "minimum-jerk").sample(t)):
        np.testing.assert_allclose(a, b, atol=1e-12)


@pytest.mark.parametrize("kwargs, message", [
    (dict(times=(0, 1, 1), positions=(0, 1, 2)), "strictly increasing"),
    (dict(times=(0, 2, 1), positions=(0, 1, 2)), "strictly increasing"),
    (dict(times=(0,), positions=(0,)), "at least 2"),
    (dict(times=(0, 1), positions=(0, 1, 2)), "one position per time"),
    (dict(times=(-1, 1), positions=(0, 1)), ">= 0"),
    (dict(times=(0, math.inf), positions=(0, 1)), "finite"),
    (dict(times=(0, 1), positions=(0, math.nan)), "finite"),
    (dict(times=(0, 1), positions=(0, 1), shape="cubic"), "choose from"),
])
def test_via_points_are_validated(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ViaPoints(**kwargs)


def test_a_recording_reproduces_a_cubic_exactly():
    """A not-a-knot cubic spline through samples of a cubic is that cubic."""
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(0, 5, 12))
    t[0] = 0.0
    cubic = np.polynomial.Polynomial([0.3, -1.0, 0.5, 0.2])
    ref = Recorded(t, cubic(t))
    ts = np.linspace(0, t[-1], 777)
    q, dq, ddq = ref.sample(ts)
    np.testing.assert_allclose(q, cubic(ts), atol=1e-12)
    np.testing.assert_allclose(dq, cubic.deriv(1)(ts), atol=1e-11)
    np.testing.assert_allclose(ddq, cubic.deriv(2)(ts), atol=1e-10)


def test_a_recorded_sine_at_1_khz_gives_its_derivatives():
    """q = 0.5 sin(2 t) at 1 kHz over 5 s: the spline's error is O(h^4) in q, O(h^3) in dq and
    O(h^2) in ddq. Measured: 2.8e-14, 7.8e-10 and 3.1e-6 rad (/s, /s^2) over the whole span,
    worst at the ends where not-a-knot is least accurate; 2.1e-14, 6.4e-11 and 6.7e-7 more
    than 50 ms inside. The bounds are about three times those."""
    t = np.arange(5001) / 1000.0
    ref = Recorded(t, 0.5 * np.sin(2 * t))
    ts = np.linspace(0, 5, 4321)
    q, dq, ddq = ref.sample(ts)
    errors = np.abs([q - 0.5 * np.sin(2 * ts), dq - np.cos(2 * ts), ddq + 2 * np.sin(2 * ts)])
    inner = (ts > 0.05) & (ts < 4.95)
    assert np.all(errors.max(axis=1) < [1e-13, 3e-9, 1e-5])
    assert np.all(errors[:, inner].max(axis=1) < [1e-13, 2e-10, 2e-6])


def test_a_recording_is_not_defined_outside_its_times():
    ref = Recorded(np.linspace(0, 2, 21), np.zeros(21))
    with pytest.raises(ValueError, match=r"defined on t = 0 \.\.\. 2 s only, asked at t = 2\.5"):
        ref.sample(np.array([1.0, 2.5]))
    with pytest.raises(ValueError, match="asked at t = -0.1"):
        ref.sample(np.array([-0.1]))
    q, _, _ = ref.sample(np.array([2.0 + 1e-12]))  # the rounding of k dt at the last step
    assert q.shape == (1,)


@pytest.mark.parametrize("t, q, message", [
    ([0, 1, 2], [0, 1, 2], "at least 4"),
    ([0, 1, 1, 2], [0, 1, 2, 3], "strictly increasing"),
    ([0, 1, 2, 3], [0, math.nan, 2, 3], r"Recorded\.q\[1\] = nan must be finite"),
    ([0, 1, 2, 3], [0, 1, 2], "one position per time"),
])
def test_recordings_are_validated(t, q, message):
    with pytest.raises(ValueError, match=message):
        Recorded(np.array(t, float), np.array(q, float))


def test_a_scenario_samples_every_kind_and_knows_when_it_needs_the_stream():
    paper = paper_cases(2)["II"]
    assert not paper.streamed
    t = np.linspace(0, 3, 31)
    q, dq, ddq = paper.sample(t)
    assert q.shape == dq.shape == ddq.shape == (31, 2)
    np.testing.assert_array_equal(q, paper.reference_angles(t))
    np.testing.assert_allclose(dq[:, 1], 0.7854 * np.cos(t), atol=1e-15)
    points = ViaPoints((0, 1), (0.0, 0.7854))
    mixed = Scenario("m", "mixed", (LinkReference(offset=0.7854), points), (0.0, 0.0))
    assert mixed.streamed and mixed.step_links == [0]  # a via-point move is never a step
    q, dq, _ = mixed.sample(t)
    np.testing.assert_array_equal(q[:, 1], points.sample(t)[0])
    np.testing.assert_array_equal(mixed.reference_angles(t), q)
    np.testing.assert_array_equal(mixed.x0, [0, 0, 0, 0])

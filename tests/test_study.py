"""The study's runs against closed forms, and its bookkeeping."""
import math

import numpy as np
import pytest

from sim.core.linearisation import operating_point_model
from sim.core.scenarios import paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.gravity_floor import gravity_reference_eci
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller
from sim.studies.paper.run import run_study


def test_ismc_on_its_surface_follows_the_surface_ode(arm2):
    """With s(0) = 0 and M-scaled switching on the exact model, e obeys
    e'' + 13 e' + 13 e = 0 (eq. 12) up to the chattering band; closed form from e(0), e'(0) = 0."""
    reading = resolve_reading("ismc-inertia+ismc-zero-start")
    settings = SimulationSettings(duration=3.0)
    (run,) = run_study(arm2, ["I"], ["ismc"], reading, settings)
    l1, l2 = np.roots([1, 13, 13])
    e0 = 0.7854
    t = run.trajectory.t
    e_closed = e0 * (l2 * np.exp(l1 * t) - l1 * np.exp(l2 * t)) / (l2 - l1)
    e = run.q_ref - run.trajectory.q
    np.testing.assert_allclose(e, np.column_stack([e_closed, e_closed]), atol=2e-4)
    # its MSE over the horizon is fixed by alpha1, alpha2 and e(0) alone
    np.testing.assert_allclose(run.mse, np.mean(e_closed**2), rtol=2e-3)


def test_runs_are_reproducible(arm2):
    settings = SimulationSettings(dt=1e-3, duration=0.5)
    a = run_study(arm2, ["I"], ["lqrt"], resolve_reading("paper"), settings)[0]
    b = run_study(arm2, ["I"], ["lqrt"], resolve_reading("paper"), settings)[0]
    np.testing.assert_array_equal(a.trajectory.x, b.trajectory.x)
    assert a.step.keys() == {"link1", "link2"}


def test_gravity_reference_eci_closed_form(arm2):
    """Case I holds q = (pi/4, pi/4): G1 = (m1/2 + m2) g l1 cos(pi/4), G2 = 0 (link 2 vertical)."""
    settings = SimulationSettings(dt=1e-3, duration=2.0)
    eci = gravity_reference_eci(arm2, paper_cases()["I"], settings)
    g1 = 2.5 * 9.81 * 0.5 * math.cos(0.7854) + 9.81 * 0.5 * math.cos(2 * 0.7854)
    assert eci[0] == pytest.approx(g1**2 * 2.0, rel=1e-9)
    assert eci[1] == pytest.approx((9.81 * 0.5 * math.cos(2 * 0.7854)) ** 2 * 2.0, abs=1e-12)


def test_ismc_link_two_switching_drives_link_one_away_from_its_surface(arm2):
    """docs/interpretation.md §3: with M(0)^-1 = [[4.8, -12], [-12, 36]] the switching of
    link 2 pushes s1 up (10.2 -> 13.2) until s2 reaches 0 (0.0895 s); then s1 falls at
    delta / M11 = 4 rad/s^2 and reaches 0 only at 2.99 s."""
    np.testing.assert_allclose(np.linalg.inv(arm2.M([0.0, 0.0])), [[4.8, -12.0], [-12.0, 36.0]])
    case = paper_cases()["I"]
    law = design_controller("ismc", arm2, resolve_reading("paper"))
    traj = Simulator(arm2, law, SimulationSettings(duration=3.5), mode="vm").simulate(
        case.x0, reference_input(case))
    e = case.reference_angles(traj.t) - traj.q
    s = -traj.dq + 13 * e + 13 * traj.xi[:, :2] - traj.xi[:, 2:]   # eq. (10), dq_r = 0
    np.testing.assert_allclose(s[0], [13 * 0.7854] * 2)
    assert s[:, 0].max() == pytest.approx(13.2, abs=0.05)
    first_zero = [traj.t[np.argmax(s[:, i] <= 0)] for i in range(2)]
    assert first_zero[1] == pytest.approx(0.0895, abs=2e-4)
    assert first_zero[0] == pytest.approx(2.99, abs=0.01)


def test_oismc_surface_poles(arm2):
    """On its surface OISMC's error follows A - B K_o of the design model, whatever the plant:
    eigenvalues -179, -3.03, -1.06, -1.00 (docs/interpretation.md, verdict)."""
    linear = operating_point_model(arm2)
    K = design_controller("oismc", arm2, resolve_reading("paper")).gains["K_o"]
    poles = np.sort(np.linalg.eigvals(linear.A - linear.B @ K).real)
    np.testing.assert_allclose(poles, [-179.247, -3.034, -1.059, -1.000], atol=2e-3)

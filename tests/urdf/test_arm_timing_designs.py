"""Per-arm designs for the loop the law runs in (issue 20): the boundary layer a sampled
switching law holds, the discrete Riccati gain at the control period, the model's own
friction in the model-based laws, per-joint super-twisting gains.

Each rule is tested where it can fail: the designed law is stable as sampled, and the same
law without the rule (a thinner layer, the continuous Riccati gain) is not.
"""
import math

import casadi as ca
import numpy as np
import pytest

from sim.controllers.arm_design import (
    DISTURBANCE_BOUND,
    LoopTiming,
    boundary_layer,
    inverse_inertia_bounds,
)
from sim.controllers.base import ReferenceSample
from sim.controllers.design import lqr_gain, zero_order_hold
from sim.controllers.model_terms import NominalDynamics
from sim.core.model import load_model
from sim.core.scenarios import design_pose
from sim.engine.hardware import load_profile, profile_path
from sim.engine.settings import SimulationSettings
from sim.engine.stability import check_stability
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import controller_settings, design_controller, loop_timing

PAPER = resolve_reading("paper")
SETTINGS = SimulationSettings(dt=1e-4, duration=1.0)


@pytest.fixture(scope="module")
def lab():
    return load_profile(profile_path("lab_any_arm"))


@pytest.fixture(scope="module")
def panda(urdf_models):
    return load_model(urdf_models / "panda")


def test_loop_timing_of_the_ideal_loop_and_of_a_sampled_profile(lab):
    assert loop_timing(SETTINGS) == LoopTiming(period=1e-4)
    timing = loop_timing(SETTINGS, lab)
    assert timing.sampled and timing.period == 1e-3
    assert timing.lag == pytest.approx(1e-3 + 1 / (2 * math.pi * 200.0), rel=1e-15)
    assert timing.riccati_period == 1e-3 and LoopTiming(1e-4).riccati_period == 0.0
    for bad in ({"period": 0.0}, {"period": math.nan}, {"period": 1e-3, "lag": -1e-3}):
        with pytest.raises(ValueError, match="LoopTiming"):
            LoopTiming(**bad)


def test_ismc_per_arm_switching_is_a_torque_with_the_layer_its_timing_holds(panda, lab):
    timing = loop_timing(SETTINGS, lab)
    st = controller_settings("ismc", PAPER, panda, timing)
    delta = 1.2 * DISTURBANCE_BOUND
    assert st.switching_scale == "identity" and st.delta == (delta,) * panda.n
    assert st.surface == "zero-start"
    expected = 2 * (timing.period + timing.lag) * delta * inverse_inertia_bounds(panda)
    np.testing.assert_allclose(st.boundary_layer, expected, rtol=1e-15)
    np.testing.assert_allclose(boundary_layer(timing, [delta], [2.0]),
                               [2 * (timing.period + timing.lag) * delta * 2.0], rtol=1e-15)
    # the ideal loop's layer is the one its step dt holds: ten times thinner per period
    ideal = controller_settings("ismc", PAPER, panda, loop_timing(SETTINGS))
    np.testing.assert_allclose(ideal.boundary_layer,
                               2 * 1e-4 * delta * inverse_inertia_bounds(panda), rtol=1e-15)


@pytest.mark.parametrize("law, factor", [("ismc", 16), ("oismc", 16)])
def test_the_layer_keeps_the_sampled_loop_stable_and_a_thinner_one_does_not(panda, lab, law,
                                                                             factor):
    """Inside the layer the sampled loop (1 kHz, a period of delay, the 200 Hz rate filter)
    is stable; a layer ``factor`` times thinner is not. (The row-sum rule, ISMC's and the
    per-arm OISMC's on accelerations, is conservative on Panda: both stable up to 8 times
    thinner, unstable from 16, measured.)"""
    timing = loop_timing(SETTINGS, lab)
    q = design_pose(panda)
    designed = design_controller(law, panda, PAPER, timing)
    report = check_stability(panda, designed, SETTINGS, lab, q=q, inside_layer=True)
    assert report.numerically_stable, report.step_radius
    assert "boundary layer" in " ".join(report.notes)
    layer = controller_settings(law, PAPER, panda, timing).boundary_layer
    thinner = (tuple(np.asarray(layer, float).ravel() / factor) if isinstance(layer, tuple)
               else layer / factor)
    thin = design_controller(law, panda, PAPER, timing, boundary_layer=thinner)
    assert not check_stability(panda, thin, SETTINGS, lab, q=q, inside_layer=True).numerically_stable
    # a bounded switching term is not what the default check judges
    assert check_stability(panda, thin, SETTINGS, lab, q=q).numerically_stable


def test_super_twisting_per_arm_layer_holds_the_sampled_loop_and_a_thinner_one_does_not(panda,
                                                                                       lab):
    """The per-arm super-twisting is linear inside ``phi = (2 k1 (T + lag))^2``: the sampled
    loop is stable there (linearised through the layer), and with a layer 16 times thinner
    (``loop_delay`` 4 times shorter) it is not, as ISMC's and OISMC's layers. In the ideal
    loop ``tau`` is the step."""
    timing = loop_timing(SETTINGS, lab)
    q = design_pose(panda)
    st = controller_settings("super_twisting", PAPER, panda, timing)
    assert st.loop_delay == timing.period + timing.lag
    assert controller_settings("super_twisting", PAPER, panda,
                               loop_timing(SETTINGS)).loop_delay == SETTINGS.dt
    designed = design_controller("super_twisting", panda, PAPER, timing)
    np.testing.assert_allclose(designed.gains["phi"], (2 * st.loop_delay * designed.gains["k1"])
                               ** 2, rtol=1e-15)
    report = check_stability(panda, designed, SETTINGS, lab, q=q)
    assert report.numerically_stable, report.step_radius
    assert "boundary layer" in " ".join(report.notes)
    thin = design_controller("super_twisting", panda, PAPER, timing,
                             loop_delay=st.loop_delay / 4)
    assert not check_stability(panda, thin, SETTINGS, lab, q=q).numerically_stable


def test_zero_order_hold_and_the_discrete_gain_tend_to_the_continuous_ones():
    A = np.array([[0.0, 1.0], [-4.0, -0.5]])
    B = np.array([[0.0], [2.0]])
    T = 1e-3
    A_d, B_d = zero_order_hold(A, B, T)
    # closed form of the ZOH for this A: A_d = expm(A T), B_d = A^-1 (A_d - I) B
    from scipy.linalg import expm

    np.testing.assert_allclose(A_d, expm(A * T), rtol=1e-13)
    np.testing.assert_allclose(B_d, np.linalg.solve(A, (A_d - np.eye(2)) @ B), rtol=1e-9)
    Q, R = np.diag([10.0, 1.0]), np.array([[0.1]])
    K_c = lqr_gain(A, B, Q, R)
    errors = [np.abs(lqr_gain(A, B, Q, R, period) - K_c).max() / np.abs(K_c).max()
              for period in (1e-2, 1e-3, 1e-4)]
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-3, errors


@pytest.mark.parametrize("law", ["lqrt", "oismc"])
def test_the_discrete_riccati_gain_holds_the_sampled_loop_the_continuous_one_does_not(panda, lab,
                                                                                      law):
    timing = loop_timing(SETTINGS, lab)
    q = design_pose(panda)
    assert controller_settings(law, PAPER, panda, timing).period == 1e-3
    # the per-arm gains act on accelerations (their poles sit at the bandwidth either way);
    # on torques, with the diagonal bandwidth weights, the continuous gain puts poles near
    # 1,300 1/s, which a 1 kHz loop with a period of delay cannot hold
    torques = {"input_scale": "none"}
    discrete = design_controller(law, panda, PAPER, timing, **torques)
    continuous = design_controller(law, panda, PAPER, timing, period=0.0, **torques)
    assert check_stability(panda, discrete, SETTINGS, lab, q=q).numerically_stable
    assert not check_stability(panda, continuous, SETTINGS, lab, q=q).numerically_stable


def test_the_model_based_laws_cancel_the_models_own_friction(panda):
    """Panda's URDF damping (b = 0.003 N m s) is in the nominal torques; a planar arm, with no
    friction terms, gets exactly M a + V + G."""
    nominal = NominalDynamics(panda)
    rng = np.random.default_rng(5)
    q, dq, a = (rng.normal(size=panda.n) for _ in range(3))
    at = ReferenceSample(q=ca.DM(q), dq=ca.DM(dq), ddq=ca.DM(a))  # unused without a band
    tau = np.asarray(ca.evalf(nominal.inverse_dynamics(ca.DM(q), ca.DM(dq), ca.DM(a), at))).ravel()
    expected = panda.M(q) @ a + panda.V(q, dq) + panda.G(q) + panda.friction(dq)
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)
    assert np.abs(panda.friction(dq)).max() > 1e-4  # the term is there to be checked
    ct = design_controller("computed_torque", panda)
    ref = ReferenceSample(q=ca.DM(q), dq=ca.DM(dq), ddq=ca.DM(a))
    u = np.asarray(ca.evalf(ct.output(ca.DM(np.r_[q, dq]), ca.DM.zeros(0), ref))).ravel()
    np.testing.assert_allclose(u, expected, rtol=1e-12, atol=1e-12)


def test_a_model_without_friction_gets_no_friction_term(arm2):
    assert NominalDynamics(arm2).friction(ca.SX.sym("dq", 2)) is None


def test_super_twisting_gains_per_joint_from_the_inverse_inertia_rows(panda):
    ctl = design_controller("super_twisting", panda)
    D = ctl.settings.disturbance_rate
    L = D * inverse_inertia_bounds(panda)
    np.testing.assert_allclose(ctl.rate_bound, L, rtol=1e-15)
    np.testing.assert_allclose(ctl.gains["k1"].ravel(), 1.5 * np.sqrt(L), rtol=1e-15)
    np.testing.assert_allclose(ctl.gains["k2"].ravel(), 1.1 * L, rtol=1e-15)
    lo, _ = ctl.inertia_range
    assert np.all(L <= math.sqrt(panda.n) * D / lo * (1 + 1e-12))  # never above the common bound
    assert L.min() < 0.2 * math.sqrt(panda.n) * D / lo


def _point(n, n_xi, seed=11):
    rng = np.random.default_rng(seed)
    x, xi = rng.normal(size=2 * n), rng.normal(size=n_xi)
    ref = ReferenceSample(*(ca.DM(rng.normal(size=n)) for _ in range(3)))
    return x, xi, ref


def _evaluate(ctl, x, xi, ref):
    return np.asarray(ca.evalf(ctl.output(ca.DM(x), ca.DM(xi), ref))).ravel()


def test_feedforward_gives_a_law_with_gravity_only_the_inertial_and_coriolis_terms(panda):
    # per arm on accelerations: V + G + F of its own, so the feedforward adds M(q_r) ddq_r only
    assert design_controller("lqrt", panda).model_terms == {"V", "G", "F"}
    assert design_controller("lqrt", panda, feedforward="inverse-dynamics").missing == {"M"}
    lqrt = design_controller("lqrt", panda, input_scale="none")  # on torques: G + F of its own
    assert lqrt.model_terms == {"G", "F"}
    fed = design_controller("lqrt", panda, feedforward="inverse-dynamics", input_scale="none")
    assert fed.missing == {"M", "V"}
    x, xi, ref = _point(panda.n, lqrt.n_states)
    q_r, dq_r, ddq_r = (np.asarray(v).ravel() for v in (ref.q, ref.dq, ref.ddq))
    np.testing.assert_allclose(_evaluate(fed, x, xi, ref),
                               _evaluate(lqrt, x, xi, ref) + panda.M(q_r) @ ddq_r
                               + panda.V(q_r, dq_r), rtol=1e-11, atol=1e-11)


def test_lqrt_per_arm_acts_on_accelerations_with_its_poles_at_the_bandwidth(panda):
    """u = V + G + F - M(q) K [x - x_r; x_e]: at the design pose each joint is a triple
    integrator in v, and the bandwidth weights with R = I put its three poles at -omega
    (with the model's friction cancelled at the measured rate, ``friction_band=None``; at the
    reference velocity, the per-arm default, Panda's damping of 0.003 N m s/rad stays in the
    loop and moves them to 8-12.4 1/s)."""
    from sim.engine.stability import check_stability

    lqrt = design_controller("lqrt", panda, friction_band=None)
    assert lqrt.input_scale == "inertia" and lqrt.effort_limit is not None
    report = check_stability(panda, lqrt, SETTINGS, q=design_pose(panda))
    poles = report.poles[np.abs(report.poles) > 1e-6]
    np.testing.assert_allclose(np.abs(poles), 10.0, rtol=2e-2)


def test_oismc_per_arm_acts_on_accelerations_with_its_poles_at_the_bandwidth(panda):
    """u = M(q) u_o - delta_o sat(s / phi) + V + G + F: at the design pose each joint is a
    double integrator in v, R_o = I puts its two poles at -omega, and the surface of eq. (25)
    is the rate error in rad/s (F = [0 I]); its layer is ISMC's (row sums of M^-1)."""
    from sim.controllers.arm_design import (
        LoopTiming,
        boundary_layer,
        inverse_inertia_bounds,
    )
    from sim.engine.stability import check_stability

    oismc = design_controller("oismc", panda, friction_band=None)
    assert oismc.settings.input_scale == "inertia"
    n = panda.n
    np.testing.assert_allclose(oismc.F, np.hstack([np.zeros((n, n)), np.eye(n)]), atol=1e-9)
    report = check_stability(panda, oismc, SETTINGS, q=design_pose(panda))
    poles = report.poles[np.abs(report.poles) > 1e-6]
    np.testing.assert_allclose(np.abs(poles), 10.0, rtol=2e-2)
    expected = boundary_layer(LoopTiming(SETTINGS.dt), 3.6 * np.ones(n),
                              inverse_inertia_bounds(panda))
    np.testing.assert_allclose(oismc.gains["phi"].ravel(), expected, rtol=1e-12)


def test_oismc_settings_refuse_a_partial_layer_and_an_unknown_scale():
    from sim.controllers.oismc import OISMCSettings

    with pytest.raises(ValueError, match="boundary_layer"):
        OISMCSettings(boundary_layer=(0.1, 0.0))
    with pytest.raises(ValueError, match="input_scale"):
        OISMCSettings(input_scale="mass")


def test_lqrt_keeps_its_command_within_the_drives_and_its_direction(panda):
    """Beyond the effort limits the feedback is scaled as a whole (direction kept) so that
    every joint's torque is within its limit, and no joint integrates meanwhile; within
    them the law is unscaled and integrates the error."""
    lqrt = design_controller("lqrt", panda)
    n = panda.n
    limit = np.asarray(panda.limits.effort)
    q = design_pose(panda)
    x, xi = ca.DM(np.r_[q, np.zeros(n)]), ca.DM.zeros(n)
    for step, scaled in ((1.5, True), (1e-3, False)):
        ref = ReferenceSample(ca.DM(q + step), ca.DM.zeros(n), ca.DM.zeros(n))
        u = np.asarray(ca.evalf(lqrt.output(x, xi, ref))).ravel()
        feedforward, feedback = (np.asarray(ca.evalf(t)).ravel() for t in lqrt._terms(x, xi, ref))
        assert np.all(np.abs(u) <= limit * (1 + 1e-12))
        alpha = float(ca.evalf(lqrt.feedback_scale(ca.DM(feedforward), ca.DM(feedback))))
        np.testing.assert_allclose(feedforward - u, alpha * feedback, rtol=1e-12, atol=1e-12)
        assert (alpha < 1) == scaled and (np.abs(feedforward - feedback) > limit).any() == scaled
        rate = np.asarray(ca.evalf(lqrt.integrand(x, xi, ref, ca.DM(u)))).ravel()
        np.testing.assert_allclose(rate, np.zeros(n) if scaled else np.full(n, step), rtol=1e-12)
    # a command beyond a limit (a hardware profile's clip) stops the integration too
    ref = ReferenceSample(ca.DM(q + 1e-3), ca.DM.zeros(n), ca.DM.zeros(n))
    rate = np.asarray(ca.evalf(lqrt.integrand(x, xi, ref, ca.DM(2 * limit)))).ravel()
    np.testing.assert_array_equal(rate, np.zeros(n))

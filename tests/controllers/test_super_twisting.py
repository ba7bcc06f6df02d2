"""Super-twisting: gains from the disturbance bound and M's range, the law, its sliding
accuracy, its limit without twisting, the engine."""
import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from sim.controllers.arm_design import (
    inertia_bounds,
    inverse_inertia_bounds,
    joint_ranges,
)
from sim.controllers.computed_torque import (
    ComputedTorqueSettings,
    design_computed_torque,
)
from sim.controllers.super_twisting import SuperTwistingSettings, design_super_twisting
from sim.core.linearisation import operating_point_model
from sim.core.scenarios import STEP_HEIGHT, paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from tests.conftest import appendix_i_numpy, evaluate_law
from tests.controllers.numpy_loop import closed_loop, reference

X = np.array([0.3, -0.4, 0.5, -0.2])
Q_R, DQ_R, DDQ_R = np.array([0.7854, 0.2]), np.array([0.0, 0.1]), np.array([0.0, -0.3])
#: A torque disturbance on each joint, 1 N m at 5 rad/s: its rate reaches D = 5 N m/s.
SINE = [0.0, 0.0, 1.0, 5.0] * 2


def _design(model, **settings):
    return design_super_twisting(SuperTwistingSettings(**settings), model,
                                 operating_point_model(model))


def _arm2_inertia_extremes(p, lower=-math.pi, upper=math.pi):
    """Appendix I's M depends on q2 alone: its extreme eigenvalues over a dense q2 grid."""
    values = np.array([np.linalg.eigvalsh(appendix_i_numpy([0.0, q2], [0.0, 0.0], p)[0])
                       for q2 in np.linspace(lower, upper, 20001)])
    return values.min(), values.max()


def _limited(model, lower, upper):
    """``model`` with URDF-style position limits on every joint."""
    joints = [{"limit": {"lower": lo, "upper": hi}} for lo, hi in zip(lower, upper)]
    return dataclasses.replace(model, manifest={**model.manifest, "joints": joints})


def test_ranges_fall_back_to_a_full_turn_without_limits(arm2):
    lower, upper, assumed = joint_ranges(arm2)
    np.testing.assert_array_equal(lower, [-math.pi, -math.pi])
    np.testing.assert_array_equal(upper, [math.pi, math.pi])
    assert assumed == [0, 1]
    lower, upper, assumed = joint_ranges(_limited(arm2, [-1.0, 0.5], [1.0, 2.5]))
    np.testing.assert_array_equal(lower, [-1.0, 0.5])
    np.testing.assert_array_equal(upper, [1.0, 2.5])
    assert assumed == []
    lower, upper, assumed = joint_ranges(_limited(arm2, [-1.0, 4.0], [1.0, math.inf]))
    np.testing.assert_array_equal(lower, [-1.0, -math.pi])  # one limit alone is no range
    np.testing.assert_array_equal(upper, [1.0, math.pi])
    assert assumed == [1]


@pytest.mark.parametrize("limits", [None, ([-1.0, 0.5], [1.0, 2.5]), ([0.0, 1.2], [0.1, 1.3])])
def test_inertia_bounds_match_a_dense_sweep(arm2, limits):
    """Sampled over the joint ranges, against Appendix I's M on a dense q2 grid (the
    extremes of the planar arm lie on q2 = 0 or on the range's ends; a sample can only
    see less than the true range, so the sampled range lies inside the swept one)."""
    model = arm2 if limits is None else _limited(arm2, *limits)
    q2_range = (-math.pi, math.pi) if limits is None else (limits[0][1], limits[1][1])
    lo, hi = inertia_bounds(model)
    lo_swept, hi_swept = _arm2_inertia_extremes(arm2.p, *q2_range)
    assert lo_swept * (1 - 1e-9) <= lo <= lo_swept * (1 + 1e-6)
    assert hi_swept * (1 - 1e-6) <= hi <= hi_swept * (1 + 1e-9)


def test_inertia_bounds_are_seeded(model):
    assert inertia_bounds(model) == inertia_bounds(model)
    assert inertia_bounds(model, samples=64, seed=1) == inertia_bounds(model, samples=64, seed=1)


def test_gains_from_the_disturbance_bound(model):
    """L_i = D max_q sum_j |M^-1_ij| (never above sqrt(n) D / lambda_min(M)),
    k1 = 1.5 sqrt(L), k2 = 1.1 L, Lambda = bandwidth."""
    ctl = _design(model, bandwidth=6.0, disturbance_rate=3.0)
    lo, _ = inertia_bounds(model)
    L = 3.0 * inverse_inertia_bounds(model)
    np.testing.assert_allclose(ctl.rate_bound, L, rtol=1e-14)
    assert np.all(L <= math.sqrt(model.n) * 3.0 / lo * (1 + 1e-12))
    column = np.ones((model.n, 1))
    L = L.reshape(-1, 1)
    np.testing.assert_array_equal(ctl.gains["lam"], 6.0 * column)
    np.testing.assert_allclose(ctl.gains["k1"], 1.5 * np.sqrt(L), rtol=1e-14)
    np.testing.assert_allclose(ctl.gains["k2"], 1.1 * L, rtol=1e-14)
    faster = _design(model, bandwidth=6.0, disturbance_rate=3.0, k1_factor=9.2, k2_factor=1.5)
    np.testing.assert_allclose(faster.gains["k1"], 9.2 * np.sqrt(L), rtol=1e-14)
    np.testing.assert_allclose(faster.gains["k2"], 1.5 * L, rtol=1e-14)
    assert ctl.n_states == model.n


def test_law_at_a_hand_computed_state(arm2):
    ctl = _design(arm2, bandwidth=6.0, disturbance_rate=3.0)
    lam, k1, k2 = (ctl.gains[k].ravel() for k in ("lam", "k1", "k2"))
    assert k1[0] != k1[1]  # per joint
    w = np.array([0.4, -1.5])
    u, dxi, xi0 = evaluate_law(ctl, X, w, Q_R, DQ_R, DDQ_R)
    q, dq = X[:2], X[2:]
    M, V, G = appendix_i_numpy(q, dq, arm2.p)
    e, de = Q_R - q, DQ_R - dq
    s = de + lam * e
    assert (np.abs(s) > 0.1).all()  # both signs of s, away from 0
    expected = M @ (DDQ_R + lam * de + k1 * np.sqrt(np.abs(s)) * np.sign(s) + w) + V + G
    np.testing.assert_allclose(u, expected, rtol=1e-12)
    np.testing.assert_allclose(dxi, k2 * np.sign(s), rtol=1e-15)
    np.testing.assert_array_equal(xi0, [0.0, 0.0])


def test_the_boundary_layer_is_linear_inside_and_levants_law_outside(arm2):
    """With ``loop_delay = tau``: ``phi = (2 k1 tau)^2``; one joint inside the layer (the
    twisting ``k1 s / phi^(1/2)``, ``dw/dt = k2 s / phi``), one outside (the law as written);
    the twisting's gain inside is ``1 / (2 tau)``."""
    tau = 2.8e-3
    ctl = _design(arm2, bandwidth=6.0, disturbance_rate=3.0, loop_delay=tau)
    lam, k1, k2, phi = (ctl.gains[k].ravel() for k in ("lam", "k1", "k2", "phi"))
    np.testing.assert_allclose(phi, (2 * k1 * tau) ** 2, rtol=1e-15)
    np.testing.assert_allclose(k1 / np.sqrt(phi), 1 / (2 * tau), rtol=1e-14)
    assert "phi" not in _design(arm2).gains  # none by default
    q, dq_r = X[:2], np.array([X[2], X[3]])
    s = np.array([0.4 * phi[0], 3.0 * phi[1]])  # joint 1 inside, joint 2 outside
    q_r = q + (s - (dq_r - X[2:])) / lam  # s = de + lam e with de = 0
    w = np.array([0.4, -1.5])
    u, dxi, _ = evaluate_law(ctl, X, w, q_r, dq_r, DDQ_R)
    M, V, G = appendix_i_numpy(q, X[2:], arm2.p)
    twisting = np.array([k1[0] * s[0] / np.sqrt(phi[0]), k1[1] * np.sqrt(s[1])])
    np.testing.assert_allclose(u, M @ (DDQ_R + twisting + w) + V + G, rtol=1e-12)
    np.testing.assert_allclose(dxi, [k2[0] * 0.4, k2[1]], rtol=1e-12)
    # continuous at the layer's edge
    edge = ctl._twisting(ca.DM(phi * (1 - 1e-12))), ctl._twisting(ca.DM(phi * (1 + 1e-12)))
    np.testing.assert_allclose(*(np.asarray(v).ravel() for v in edge), rtol=1e-10)


def _sliding(arm2, ctl, dt, duration=1.5, d=SINE):
    """Case I under the sine disturbance: times and s = de + Lambda e (rad/s)."""
    case = paper_cases()["I"]
    traj = Simulator(arm2, ctl, SimulationSettings(dt=dt, duration=duration), mode="vm",
                     disturbance=True).simulate(case.x0, reference_input(case), d=d)
    assert traj.status.completed
    return traj.t, -traj.dq + ctl.gains["lam"][0, 0] * (STEP_HEIGHT - traj.q)


def test_reaches_a_second_order_sliding_band_in_finite_time_and_stays(arm2):
    """With a disturbance within the design bound (|d tau/dt| <= D), s reaches the band of a
    sampled 2-sliding mode, |s_i| <= (k2_i + L_i) dt^2 (Levant: O(dt^2); 0.72 (k2 + L) dt^2
    measured), before 0.75 s (0.52 s and 0.35 s measured for links 1 and 2, from
    s(0) = 7.9 rad/s, with the per-joint gains L = [84, 240] rad/s^3) and stays in it; the
    band shrinks with dt^2, where a first-order sliding mode's shrinks with dt. Without the
    twisting terms (k1 = k2 = 0) the same disturbance keeps s at about 1 rad/s or more."""
    ctl = _design(arm2)
    L, k2 = ctl.rate_bound, ctl.gains["k2"].ravel()
    late = {}
    for dt in (2e-4, 1e-4):
        t, s = _sliding(arm2, ctl, dt)
        band = (k2 + L) * dt ** 2
        assert np.all(np.abs(s[0]) > 1e5 * band)
        late[dt] = np.abs(s[t >= 0.75]).max(axis=0)
        assert np.all(late[dt] <= band), (dt, late[dt] / band)
    assert 3.5 <= late[2e-4].max() / late[1e-4].max() <= 4.5
    column = np.zeros((2, 1))
    t, s = _sliding(arm2, ctl.with_gains(k1=column, k2=column), 1e-4)
    assert np.abs(s[t >= 0.5]).max(axis=0).min() > 1.0


def test_without_twisting_it_is_computed_torque_with_kp_zero(arm2):
    """k1 = k2 = 0 leaves M (ddq_r + Lambda de) + V + G: computed torque with K_p = 0 and
    K_d = Lambda, the same run to the last bit (disturbed, so that s is not trivial)."""
    st = _design(arm2, bandwidth=8.0)
    zero = np.zeros((2, 1))
    plain = st.with_gains(k1=zero, k2=zero)
    ct = design_computed_torque(ComputedTorqueSettings(), arm2, None).with_gains(
        kp=zero, kd=8.0 * np.ones((2, 1)))
    case = paper_cases()["II"]
    settings = SimulationSettings(dt=1e-3, duration=1.0)
    a, b = (Simulator(arm2, ctl, settings, mode="vm", disturbance=True).simulate(
        case.x0, reference_input(case), d=SINE) for ctl in (plain, ct))
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.u, b.u)
    np.testing.assert_array_equal(a.xi, np.zeros_like(a.xi))
    full = Simulator(arm2, st, settings, mode="vm", disturbance=True).simulate(
        case.x0, reference_input(case), d=SINE)
    assert np.abs(full.x - a.x).max() > 1e-2  # the twisting terms do act


def _numpy_law(p, lam, k1, k2):
    def surface(x, ref):
        return (ref[1] - x[2:]) + lam * (ref[0] - x[:2])

    def law(x, w, ref):
        q, dq = x[:2], x[2:]
        M, V, G = appendix_i_numpy(q, dq, p)
        s = surface(x, ref)
        return M @ (ref[2] + lam * (ref[1] - dq) + k1 * np.sqrt(np.abs(s)) * np.sign(s) + w) \
            + V + G

    def rate(x, w, ref):
        return k2 * np.sign(surface(x, ref))
    return law, rate, surface


@pytest.mark.parametrize("case, dt, duration", [("I", 1e-4, 0.1), ("II", 5e-4, 0.1),
                                                ("III", 5e-4, 0.1)])
def test_engine_equals_an_independent_numpy_loop_while_reaching(arm2, tmp_path, case, dt,
                                                                duration):
    """The compiled loop against NumPy's RK4 with a zero-order hold on Appendix I's arm and
    the law written again in NumPy, to 1e-9 of each state's range, while s keeps its sign
    (its first crossing is at 0.12 s; sign(s) flipping in the sliding mode would amplify
    rounding)."""
    ctl = _design(arm2)
    lam, k1, k2 = (ctl.gains[k].ravel() for k in ("lam", "k1", "k2"))
    settings = SimulationSettings(dt=dt, duration=duration)
    scenario = paper_cases()[case]
    traj = Simulator(arm2, ctl, settings, cache=tmp_path).simulate(scenario.x0,
                                                                  reference_input(scenario))
    law, rate, surface = _numpy_law(arm2.p, lam, k1, k2)
    x, w = closed_loop(arm2.p, law, rate, scenario.x0, np.zeros(2), scenario, dt,
                       settings.steps)
    s = np.array([surface(xk, reference(scenario, k * dt)) for k, xk in enumerate(x)])
    assert (np.sign(s) == np.sign(s[0])).all(), "the window must end before s reaches 0"
    for ours, theirs in ((traj.x, x), (traj.xi, w)):
        assert (np.abs(ours - theirs) <= 1e-9 * np.abs(theirs).max(axis=0)).all()


def test_compiled_equals_virtual_machine(arm2, tmp_path):
    """Through the sliding phase too (Case III, 1 s)."""
    ctl = _design(arm2)
    settings = SimulationSettings(duration=1.0)
    case = paper_cases()["III"]
    compiled = Simulator(arm2, ctl, settings, cache=tmp_path)
    assert compiled.backend == "compiled"
    a = compiled.simulate(case.x0, reference_input(case))
    b = Simulator(arm2, ctl, settings, mode="vm").simulate(case.x0, reference_input(case))
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.xi, b.xi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-12)


@pytest.mark.parametrize("field, value", [("bandwidth", 0.0), ("disturbance_rate", -1.0),
                                          ("k1_factor", float("nan")), ("k2_factor", 1.0),
                                          ("k2_factor", 0.5), ("loop_delay", -1e-3),
                                          ("loop_delay", float("inf"))])
def test_settings_reject_bad_values(field, value):
    with pytest.raises(ValueError, match=f"{field} = "):
        SuperTwistingSettings(**{field: value})


def test_a_model_whose_inertia_is_not_positive_definite_is_refused(arm2):
    """Negative masses cannot be loaded; scaled to zero, M(q) is singular and L undefined."""
    singular = dataclasses.replace(arm2, p=arm2.p * np.array([0, 0, 1, 1, 1, 1]))
    with pytest.raises(ValueError, match="not positive definite"):
        inertia_bounds(singular)

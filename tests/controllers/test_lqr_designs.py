"""LQRT (eqs. 19-22) and OISMC (eqs. 23-28) against SciPy's Riccati solution and their laws."""
import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

from sim.controllers.design import augment_with_integrator, lqr_gain
from sim.controllers.lqrt import LQRTSettings, design_lqrt
from sim.controllers.oismc import OISMCSettings, design_oismc
from sim.core.linearisation import operating_point_model
from tests.conftest import appendix_i_numpy, evaluate_law

X = np.array([0.3, -0.4, 0.5, -0.2])
Q_R, DQ_R, DDQ_R = np.array([0.7854, 0.2]), np.array([0.0, 0.1]), np.array([0.0, -0.3])


def _care_gain(A, B, Q, R):
    P = solve_continuous_are(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P)


@pytest.mark.parametrize("source", ["exact", "appendix-ii"])
def test_lqr_gain_matches_scipy(arm2, source):
    lin = operating_point_model(arm2, source)
    A_aug, B_aug = augment_with_integrator(lin)
    for A, B, Q, R in [(lin.A, lin.B, np.eye(4), 0.05 * np.eye(2)),
                       (A_aug, B_aug, np.eye(6), 0.01 * np.eye(2))]:
        np.testing.assert_allclose(lqr_gain(A, B, Q, R), _care_gain(A, B, Q, R), rtol=1e-8, atol=1e-10)


def test_augmentation_blocks(arm2):
    lin = operating_point_model(arm2)
    A_aug, B_aug = augment_with_integrator(lin)
    np.testing.assert_array_equal(A_aug[:4, :4], lin.A)
    np.testing.assert_array_equal(A_aug[4:, :4], -lin.C)
    np.testing.assert_array_equal(A_aug[:, 4:], np.zeros((6, 2)))
    np.testing.assert_array_equal(B_aug, np.vstack([lin.B, np.zeros((2, 2))]))


def test_lqrt_law(arm2):
    lin = operating_point_model(arm2)
    ctl = design_lqrt(LQRTSettings(), arm2, lin)
    A_aug, B_aug = augment_with_integrator(lin)
    K = _care_gain(A_aug, B_aug, np.eye(6), 0.01 * np.eye(2))
    xe = np.array([0.1, -0.3])
    u, dxi, xi0 = evaluate_law(ctl, X, xe, Q_R, DQ_R, DDQ_R)
    np.testing.assert_allclose(u, -K @ np.concatenate([X, xe]), rtol=1e-8)
    np.testing.assert_allclose(dxi, Q_R - X[:2], rtol=1e-12)
    np.testing.assert_array_equal(xi0, [0, 0])


@pytest.mark.parametrize("compensation", ["none", "gravity-coriolis"])
def test_oismc_law(arm2, compensation):
    lin = operating_point_model(arm2)
    st = OISMCSettings(compensation=compensation)
    ctl = design_oismc(st, arm2, lin)
    K = _care_gain(lin.A, lin.B, np.eye(4), 0.05 * np.eye(2))
    F = np.linalg.inv(lin.B.T @ lin.B) @ lin.B.T
    np.testing.assert_allclose(F @ lin.B, np.eye(2), atol=1e-12)
    e = X - np.concatenate([Q_R, DQ_R])
    xi = np.array([0.02, -0.01, 0.3, 0.4])
    u, dxi, xi0 = evaluate_law(ctl, X, xi, Q_R, DQ_R, DDQ_R)
    s = F @ e - xi[2:] - xi[:2]
    u_o = -K @ e
    expected = u_o - 5.0 * np.sign(s)
    if compensation != "none":
        _, V, G = appendix_i_numpy(X[:2], X[2:], arm2.p)
        expected = expected + V + G
    np.testing.assert_allclose(u, expected, rtol=1e-8)
    np.testing.assert_allclose(dxi, np.concatenate([F @ (lin.A @ e + lin.B @ u_o), [0, 0]]), rtol=1e-8)
    np.testing.assert_allclose(xi0, np.concatenate([[0, 0], F @ e]), rtol=1e-12)


def test_oismc_literal_eq9_sign_flips_the_error(arm2):
    lin = operating_point_model(arm2)
    ctl = design_oismc(OISMCSettings(error_sign="reference-minus-state"), arm2, lin)
    K = _care_gain(lin.A, lin.B, np.eye(4), 0.05 * np.eye(2))
    e = np.concatenate([Q_R, DQ_R]) - X
    F = np.linalg.inv(lin.B.T @ lin.B) @ lin.B.T
    s = np.array([0.3, -0.2])
    xi = np.concatenate([[0, 0], F @ e - s])
    u, _, xi0 = evaluate_law(ctl, X, xi, Q_R, DQ_R, DDQ_R)
    np.testing.assert_allclose(u, -K @ e - 5.0 * np.sign(s), rtol=1e-8)
    np.testing.assert_allclose(xi0, np.concatenate([[0, 0], F @ e]), rtol=1e-12)


def test_settings_validation():
    with pytest.raises(ValueError, match="r_weight = 0"):
        LQRTSettings(r_weight=0)
    with pytest.raises(ValueError, match="compensation = 'full'.*choose from"):
        OISMCSettings(compensation="full")


def test_appendix_ii_design_only_for_two_links():
    from sim.core.model import load_model

    with pytest.raises(ValueError, match="only for the 2-link arm"):
        operating_point_model(load_model("arm3"), "appendix-ii")

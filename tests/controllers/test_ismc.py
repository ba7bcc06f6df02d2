"""ISMC against eqs. (10), (14), (15) at hand-computed states."""
import numpy as np
import pytest

from sim.controllers.ismc import ISMCSettings, design_ismc
from sim.core.linearisation import operating_point_model
from tests.conftest import appendix_i_numpy, evaluate_law

X = np.array([0.3, -0.4, 0.5, -0.2])
XI = np.array([0.05, -0.02, 0.0, 0.0])
Q_R, DQ_R, DDQ_R = np.array([0.7854, 0.2]), np.array([0.0, 0.1]), np.array([0.0, -0.3])


def _expected(arm2, settings, xi, scale_by_M=False):
    q, dq = X[:2], X[2:]
    M, V, G = appendix_i_numpy(q, dq, arm2.p)
    e, de = Q_R - q, DQ_R - dq
    a1, a2, d = settings.alpha1, settings.alpha2, settings.delta
    s = de + a1 * e + a2 * xi[:2] - xi[2:]
    u_eq = M @ (DDQ_R + a1 * de + a2 * e) + V + G
    sw = d * np.sign(s)
    return u_eq + (M @ sw if scale_by_M else sw), e


def test_law_as_printed(arm2):
    st = ISMCSettings()
    ctl = design_ismc(st, arm2, operating_point_model(arm2))
    u, dxi, xi0 = evaluate_law(ctl, X, XI, Q_R, DQ_R, DDQ_R)
    expected, e = _expected(arm2, st, XI)
    np.testing.assert_allclose(u, expected, rtol=1e-12)
    np.testing.assert_allclose(dxi, np.concatenate([e, [0, 0]]), rtol=1e-12)
    np.testing.assert_array_equal(xi0, np.zeros(4))  # as printed, s(0) = alpha1 e(0)


def test_switching_scaled_by_inertia(arm2):
    st = ISMCSettings(switching_scale="inertia")
    ctl = design_ismc(st, arm2, operating_point_model(arm2))
    u, _, _ = evaluate_law(ctl, X, XI, Q_R, DQ_R, DDQ_R)
    np.testing.assert_allclose(u, _expected(arm2, st, XI, scale_by_M=True)[0], rtol=1e-12)


def test_zero_start_surface_is_zero_at_t0(arm2):
    st = ISMCSettings(surface="zero-start")
    ctl = design_ismc(st, arm2, operating_point_model(arm2))
    _, _, xi0 = evaluate_law(ctl, X, XI, Q_R, DQ_R, DDQ_R)
    e, de = Q_R - X[:2], DQ_R - X[2:]
    np.testing.assert_allclose(xi0, np.concatenate([[0, 0], de + 13 * e]), rtol=1e-12)
    # with int e = 0 and s_0 = s(0), the surface starts at exactly zero
    u, _, _ = evaluate_law(ctl, X, xi0, Q_R, DQ_R, DDQ_R)
    M, V, G = appendix_i_numpy(X[:2], X[2:], arm2.p)
    np.testing.assert_allclose(u, M @ (DDQ_R + 13 * de + 13 * e) + V + G, rtol=1e-12)


def test_boundary_layer_saturates(arm2):
    st = ISMCSettings(boundary_layer=100.0)
    ctl = design_ismc(st, arm2, operating_point_model(arm2))
    u, _, _ = evaluate_law(ctl, X, XI, Q_R, DQ_R, DDQ_R)
    q, dq = X[:2], X[2:]
    M, V, G = appendix_i_numpy(q, dq, arm2.p)
    e, de = Q_R - q, DQ_R - dq
    s = de + 13 * e + 13 * XI[:2]
    np.testing.assert_allclose(u, M @ (DDQ_R + 13 * de + 13 * e) + V + G + 5 * s / 100.0, rtol=1e-12)


@pytest.mark.parametrize("field, value", [("alpha1", 0.0), ("delta", -1.0), ("alpha2", float("nan")),
                                          ("boundary_layer", -0.1)])
def test_settings_reject_bad_values(field, value):
    with pytest.raises(ValueError, match=f"{field} = "):
        ISMCSettings(**{field: value})


def test_settings_reject_unknown_reading():
    with pytest.raises(ValueError, match="surface = 'bogus'.*choose from"):
        ISMCSettings(surface="bogus")

"""The laws' friction compensation at the reference velocity (sim.controllers.model_terms).

On xArm7, whose URDF gives every joint damping 2-10 N m s/rad and Coulomb friction 1 N m
(its last joint weighs 1.4e-4 kg m^2), friction at the measured rate let computed torque
drift joint 7 by 3 rad and super-twisting diverge at 0.3 s (docs/any-arm.md before the
change); at the reference velocity ``w = dq_r + Lambda e`` every law settles (the acceptance
test, tests/urdf/test_every_arm.py).
"""
import casadi as ca
import numpy as np
import pytest

from bench.pinocchio_reference import ROBOTS
from derive.codegen.chain import write_urdf_model
from sim.controllers.arm_design import (
    BANDWIDTH,
    FRICTION_DAMPING,
    FRICTION_PHASE,
    LoopTiming,
    friction_bands,
    inverse_inertia_bounds,
)
from sim.controllers.base import ReferenceSample
from sim.controllers.computed_torque import ComputedTorqueSettings
from sim.controllers.model_terms import (
    REFERENCE_SLOPE,
    NominalDynamics,
    friction_coefficients,
)
from sim.core.model import load_model

#: xArm7's URDF: <dynamics damping friction> per joint
XARM7_B = [10, 10, 5, 5, 5, 2, 2]
XARM7_FC = [1] * 7


@pytest.fixture(scope="module")
def xarm7(tmp_path_factory):
    folder = tmp_path_factory.mktemp("xarm7") / "xarm7"
    write_urdf_model(ROBOTS / "xarm_description/urdf/xarm7.urdf", folder, tip="link7")
    return load_model(folder)


def _evaluate(expression, *symbols_and_values):
    symbols = [s for s, _ in symbols_and_values]
    values = [v for _, v in symbols_and_values]
    return np.asarray(ca.Function("f", symbols, [expression])(*values), dtype=float).ravel()


def test_the_coefficients_are_read_from_the_friction_function(xarm7, arm2):
    b, fc = friction_coefficients(xarm7)
    np.testing.assert_allclose(np.asarray(b, float).ravel(), XARM7_B, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(fc, float).ravel(), XARM7_FC, rtol=1e-12)
    assert friction_coefficients(arm2) is None
    assert friction_bands(arm2, LoopTiming(1e-4)) is None


def test_compensation_at_the_reference_velocity_saturates_within_the_band(xarm7):
    n = xarm7.n
    band = np.linspace(1e-3, 7e-3, n)
    nominal = NominalDynamics(xarm7, tuple(band))
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    qr, dqr = ca.SX.sym("qr", n), ca.SX.sym("dqr", n)
    tau = nominal.compensation(q, dq, ReferenceSample(qr, dqr, ca.SX.zeros(n)))
    rng = np.random.default_rng(7)
    for _ in range(20):
        values = [rng.normal(size=n), rng.normal(size=n), rng.normal(size=n),
                  rng.normal(scale=0.05, size=n)]
        got = _evaluate(tau, *zip((q, dq, qr, dqr), values))
        w = values[3] + REFERENCE_SLOPE * (values[2] - values[0])
        expected = np.array(XARM7_B) * w + np.clip(w / (REFERENCE_SLOPE * band), -1, 1)
        np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)
    # it holds no measured rate, and at rest on target it is the stiffness b Lambda + fc / e_b
    assert not ca.depends_on(tau, dq)
    stiffness = -np.diag(np.asarray(ca.Function("k", [q, qr, dqr], [ca.jacobian(tau, q)])(
        np.zeros(n), np.zeros(n), np.zeros(n)), dtype=float))
    np.testing.assert_allclose(stiffness, REFERENCE_SLOPE * np.array(XARM7_B) + 1 / band,
                               rtol=1e-12)


def test_without_a_band_the_friction_is_the_measured_rates(xarm7):
    n = xarm7.n
    q, dq, qr = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("qr", n)
    tau = NominalDynamics(xarm7).compensation(q, dq, ReferenceSample(qr, qr, qr))
    values = np.random.default_rng(3).normal(size=n)
    np.testing.assert_allclose(_evaluate(tau, (dq, values)),
                               np.array(XARM7_B) * values + np.sign(values), rtol=1e-14)


@pytest.mark.parametrize("timing", [LoopTiming(1e-4), LoopTiming(1e-3, 1.8e-3, True)])
def test_the_band_puts_the_crossover_where_the_lag_costs_the_stated_phase(xarm7, timing):
    """Each joint's Coulomb stiffness k = fc / e_b is the larger bound's equality: either its
    crossover on the joint alone is where the lag costs FRICTION_PHASE, or the joint's mode is
    left at the damping ratio FRICTION_DAMPING; and it exceeds neither."""
    band = np.array(friction_bands(xarm7, timing))
    mass = 1 / inverse_inertia_bounds(xarm7)
    b = np.array(XARM7_B, dtype=float)
    k = np.array(XARM7_FC) / band
    w = FRICTION_PHASE / (timing.period + timing.lag)
    loop_gain = k / np.abs(mass * (1j * w) ** 2 + b * 1j * w)
    zeta = (b + 2 * BANDWIDTH * mass) / (2 * np.sqrt(k * mass))
    assert np.all(loop_gain <= 1 + 1e-12) and np.all(zeta >= FRICTION_DAMPING - 1e-12)
    binding = np.isclose(loop_gain, 1, rtol=1e-12) | np.isclose(zeta, FRICTION_DAMPING, rtol=1e-12)
    assert binding.all()
    if timing.sampled:  # a 1 kHz loop one period late: the lag binds on the light wrist
        assert np.isclose(loop_gain[-1], 1, rtol=1e-12)


def test_settings_and_the_nominal_model_refuse_a_bad_band(xarm7):
    with pytest.raises(ValueError, match="friction_band"):
        ComputedTorqueSettings(friction_band=(1e-3, -1.0))
    with pytest.raises(ValueError, match="friction_band"):
        ComputedTorqueSettings(friction_band=[1e-3])
    with pytest.raises(ValueError, match="friction_band must be 7"):
        NominalDynamics(xarm7, (1e-3,) * 6)

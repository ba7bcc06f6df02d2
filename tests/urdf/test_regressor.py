"""The regressor ``Y`` of UR5 and Panda against Pinocchio's ``computeJointTorqueRegressor``
at 1,000 seeded states, and ``Y pi(p)`` against the model's own inverse dynamics.

Pinocchio's columns are the first 10 n of ours (same body order and parameters); ours add
per joint ``dq_i`` (viscous), ``sign(dq_i)`` (Coulomb) and ``ddq_i`` (armature).
Error measure: max abs error over max abs value over all states (issue 21).
"""
import numpy as np
import pytest

from bench.pinocchio_reference import configuration
from tests.urdf.conftest import pinocchio_model, relative_error

STATES = 1000


def _states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (STATES, n)), rng.uniform(-3, 3, (STATES, n)),
            rng.uniform(-20, 20, (STATES, n)))


@pytest.fixture(scope="module")
def regressors(real_arm):
    """Ours and Pinocchio's regressors, and the model's inverse dynamics, stacked."""
    import pinocchio as pin

    ref = pinocchio_model(real_arm)
    data = ref.createData()
    Y = real_arm.functions["Y"].map(STATES)
    q, dq, ddq = _states(real_arm.n, seed=21)
    ours = np.asarray(Y(q.T, dq.T, ddq.T, np.tile(real_arm.p[:, None], STATES)))
    ours = ours.reshape(real_arm.n, STATES, -1).transpose(1, 0, 2)  # blocks of columns
    theirs = np.array([pin.computeJointTorqueRegressor(ref, data, configuration(ref, a), b, c)
                       for a, b, c in zip(q, dq, ddq)])
    inverse = np.array([real_arm.M(a) @ c + real_arm.V(a, b) + real_arm.G(a)
                        + real_arm.friction(b) for a, b, c in zip(q, dq, ddq)])
    return real_arm, (q, dq, ddq), ours, theirs, inverse


def test_regressor_equals_pinocchio(regressors):
    model, _, ours, theirs, _ = regressors
    err = relative_error(ours[:, :, :10 * model.n], theirs)
    assert err <= 1e-9, f"{model.name}: relative error {err:.3g}"


def test_friction_and_armature_columns(regressors):
    model, (q, dq, ddq), ours, _, _ = regressors
    n = model.n
    np.testing.assert_array_equal(ours[:, :, 10 * n: 11 * n], dq[:, :, None] * np.eye(n))
    np.testing.assert_array_equal(ours[:, :, 11 * n: 12 * n],
                                  np.sign(dq)[:, :, None] * np.eye(n))
    np.testing.assert_array_equal(ours[:, :, 12 * n:], ddq[:, :, None] * np.eye(n))


def test_regressor_times_nominal_is_inverse_dynamics(regressors):
    model, _, ours, _, inverse = regressors
    pi = np.asarray(model.functions["pi"](model.p)).ravel()
    err = relative_error(ours @ pi, inverse)
    assert err <= 1e-9, f"{model.name}: relative error {err:.3g}"


def test_nominal_parameters_follow_scales_payload_and_armature(real_arm):
    """pi(p) at other runtime parameters still gives that model's inverse dynamics."""
    n = real_arm.n
    rng = np.random.default_rng(5)
    changes = {f"s{i}": rng.uniform(0.5, 1.5) for i in range(1, n + 1)}
    changes.update({"mp": 1.3, **{f"ia{i}": rng.uniform(0, 0.3) for i in range(1, n + 1)},
                    **{f"fc{i}": rng.uniform(0, 2) for i in range(1, n + 1)}})
    model = real_arm.with_parameters(changes)
    pi = np.asarray(model.functions["pi"](model.p)).ravel()
    np.testing.assert_allclose([e["nominal"] for e in real_arm.manifest["regressor"]["parameters"]],
                               np.asarray(real_arm.functions["pi"](real_arm.p)).ravel())
    for q, dq, ddq in zip(*(a[:20] for a in _states(n, seed=6))):
        tau = model.M(q) @ ddq + model.V(q, dq) + model.G(q) + model.friction(dq)
        Y = np.asarray(model.functions["Y"](q, dq, ddq, model.p))
        assert relative_error(Y @ pi, tau) <= 1e-12


def test_compiled_regressor_equals_the_virtual_machine(real_arm, tmp_path, monkeypatch):
    """The compiled loop over samples computes CasADi's values bit for bit (a still joint's
    sign(0) = 0 included), and without a compiler the VM runs after one warning."""
    from sim.identification.regressor import regressor_of

    monkeypatch.setenv("ARMCTL_CACHE", str(tmp_path / "cache"))
    q, dq, ddq = (a[:300] for a in _states(real_arm.n, seed=8))
    dq[:50, 0] = 0.0
    regressor = regressor_of(real_arm)
    compiled = regressor.samples(q, dq, ddq)
    assert regressor._mapped["compiled"] is not None
    assert list((tmp_path / "cache").glob("regressor-*.so"))
    np.testing.assert_array_equal(compiled, regressor.interpreted(q, dq, ddq))
    monkeypatch.setenv("CC", "")
    plain = regressor_of(real_arm)
    with pytest.warns(RuntimeWarning, match="no C compiler"):
        np.testing.assert_array_equal(plain.samples(q, dq, ddq), compiled)
    assert plain._mapped["compiled"] is None

"""UR5 and Panda against Pinocchio at 1,000 seeded states (issue 10's verification).

M = crba, V = nonLinearEffects - G, G = computeGeneralizedGravity, f = aba (all
without friction, which Pinocchio's algorithms leave out), A and B =
computeABADerivatives. Error measure: max abs error over max abs value, per
quantity, over all states.
"""
import numpy as np
import pytest

from bench.pinocchio_reference import accuracy
from tests.urdf.conftest import (
    REAL_ARMS,
    ROBOTS,
    frictionless,
    pinocchio_model,
    relative_error,
)

STATES = 1000


def _states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (STATES, n)), rng.uniform(-3, 3, (STATES, n)),
            rng.uniform(-20, 20, (STATES, n)))


@pytest.fixture(scope="module")
def comparison(real_arm):
    urdf = ROBOTS / REAL_ARMS[real_arm.manifest["model"]][0]
    return real_arm.name, accuracy(real_arm, urdf, states=STATES, seed=10)


@pytest.mark.parametrize("key", ["M", "V", "G", "f"])
def test_dynamics_equal_pinocchio(comparison, key):
    name, errors = comparison
    assert errors[key] <= 1e-9, f"{name} {key}: relative error {errors[key]:.3g}"


@pytest.mark.parametrize("key", ["A", "B"])
def test_jacobians_equal_compute_aba_derivatives(comparison, key):
    name, errors = comparison
    assert errors[key] <= 1e-8, f"{name} {key}: relative error {errors[key]:.3g}"


def test_friction_enters_f_as_a_torque(real_arm):
    """f with friction is Pinocchio's aba under u - b dq - fc sign(dq) (URDF coefficients
    plus a Coulomb term, so both parts are exercised)."""
    import pinocchio as pin

    n = real_arm.n
    coulomb = {f"fc{i}": 0.5 * i for i in range(1, n + 1)}
    viscous = {f"b{i}": 0.1 * i for i in range(1, n + 1)}
    model = real_arm.with_parameters({**coulomb, **viscous})
    ref = pinocchio_model(model)
    data = ref.createData()
    b, fc = np.array(list(viscous.values())), np.array(list(coulomb.values()))
    for q, dq, u in zip(*(a[:50] for a in _states(n, seed=11))):
        np.testing.assert_allclose(model.friction(dq), b * dq + fc * np.sign(dq), rtol=1e-14)
        ddq = pin.aba(ref, data, q, dq, u - b * dq - fc * np.sign(dq))
        assert relative_error(model.f(np.concatenate([q, dq]), u)[n:], ddq) <= 1e-9


def test_armature_is_pinocchios_armature(real_arm):
    """The parameters ia_i add to M's diagonal as Pinocchio's ``model.armature`` does: M
    against crba and f against aba with the same armature."""
    import pinocchio as pin

    from bench.pinocchio_reference import configuration

    n = real_arm.n
    armature = {f"ia{i}": 0.05 * i for i in range(1, n + 1)}
    model = frictionless(real_arm).with_parameters(armature)
    ref = pinocchio_model(model)
    ref.armature[:] = list(armature.values())
    data = ref.createData()
    for q, dq, u in zip(*(a[:50] for a in _states(n, seed=12))):
        qp = configuration(ref, q)
        M = pin.crba(ref, data, qp)
        assert relative_error(model.M(q), np.triu(M) + np.triu(M, 1).T) <= 1e-12
        ddq = pin.aba(ref, data, qp, dq, u)
        assert relative_error(model.f(np.concatenate([q, dq]), u)[n:], ddq) <= 1e-9

"""Physical invariants of URDF-derived models at seeded random states (as tests/physics/
does for the planar arms): M SPD, dM/dt - 2C skew, C dq = V, T = 1/2 dq^T M dq,
energy conserved without torque and friction, friction dissipates, A and B against
finite differences, and the drawn points against Pinocchio's frames."""
import casadi as ca
import numpy as np
import pytest

from sim.core.model import load_model
from sim.engine.integrators import rk4_step
from tests.conftest import SEEDS, random_state
from tests.urdf.conftest import frictionless, pinocchio_model, relative_error

MODELS = ["ur5", "panda", "panda_finger", "planar3"]


@pytest.fixture(scope="module", params=MODELS)
def model(request, urdf_models):
    return load_model(urdf_models / request.param)


@pytest.mark.parametrize("seed", SEEDS)
def test_mass_matrix_symmetric_positive_definite(model, seed):
    q, _, _ = random_state(np.random.default_rng(seed), model.n)
    M = model.M(q)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("seed", SEEDS)
def test_mdot_minus_two_c_is_skew_and_c_dq_is_v(model, seed):
    q, dq, _ = random_state(np.random.default_rng(seed), model.n)
    qs = ca.SX.sym("q", model.n)
    Mdot = ca.Function("Mdot", [qs], [ca.jtimes(ca.vec(model.functions["M"](qs, model.p)), qs,
                                                ca.DM(dq))])
    C = model.C(q, dq)
    N = np.asarray(Mdot(q)).reshape(model.n, model.n, order="F") - 2 * C
    np.testing.assert_allclose(N, -N.T, atol=1e-12 * max(1.0, np.abs(N).max()))
    assert relative_error(C @ dq, model.V(q, dq)) <= 1e-12


@pytest.mark.parametrize("seed", SEEDS)
def test_kinetic_energy_is_the_mass_matrix_form(model, seed):
    q, dq, _ = random_state(np.random.default_rng(seed), model.n)
    T, _ = model.energy(np.concatenate([q, dq]))
    assert abs(T - dq @ model.M(q) @ dq / 2) <= 1e-12 * T


def test_energy_conserved_without_torque_or_friction(model):
    """RK4 at dt = 0.1 ms for 1 s from a random state: relative energy drift < 1e-9."""
    m = frictionless(model)
    q, dq, _ = random_state(np.random.default_rng(0), m.n)
    dq = dq / 3  # 1 rad/s: a real arm's speed; RK4 error stays far below the bound
    xs, zero = ca.SX.sym("x", 2 * m.n), ca.DM.zeros(m.n)
    f = m.functions["f"]
    step = ca.Function("step", [xs], [rk4_step(lambda _t, z, w: f(z, w, m.p), xs, zero, 1e-4)])
    x0 = np.concatenate([q, dq])
    x1 = np.asarray(step.mapaccum("run", 10_000)(x0))[:, -1]
    e0, e1 = sum(m.energy(x0)), sum(m.energy(x1))
    assert abs(e1 - e0) / max(abs(e0), m.energy(x0)[0]) < 1e-9, (e0, e1)


@pytest.mark.parametrize("seed", SEEDS)
def test_friction_dissipates_exactly_its_power(model, seed):
    """With u = 0: dE/dt = -dq . F(dq) <= 0, E = T + P, dE/dt from CasADi's exact gradient."""
    rng = np.random.default_rng(seed)
    n = model.n
    params = {f"b{i}": rng.uniform(0.1, 2.0) for i in range(1, n + 1)}
    params.update({f"fc{i}": rng.uniform(0.1, 2.0) for i in range(1, n + 1)})
    m = model.with_parameters(params)
    q, dq, _ = random_state(rng, n)
    x = np.concatenate([q, dq])
    xs = ca.SX.sym("x", 2 * n)
    T, P = m.functions["energy"](xs, m.p)
    grad = ca.Function("grad", [xs], [ca.gradient(T + P, xs)])
    power = float(np.asarray(grad(x)).ravel() @ m.f(x, np.zeros(n)))
    loss = float(dq @ m.friction(dq))
    assert loss > 0
    assert abs(power + loss) <= 1e-10 * max(1.0, loss)


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_jacobians_match_central_differences(model, seed):
    rng = np.random.default_rng(seed)
    q, dq, u = random_state(rng, model.n)
    x, h = np.concatenate([q, dq]), 1e-6
    A_fd = np.column_stack([(model.f(x + h * e, u) - model.f(x - h * e, u)) / (2 * h)
                            for e in np.eye(x.size)])
    B_fd = np.column_stack([(model.f(x, u + h * e) - model.f(x, u - h * e)) / (2 * h)
                            for e in np.eye(u.size)])
    assert relative_error(model.A(x, u), A_fd) <= 1e-6
    assert relative_error(model.B(x, u), B_fd) <= 1e-6


@pytest.mark.parametrize("name", ["ur5", "panda", "panda_finger"])
def test_points_are_pinocchio_joint_origins_and_tip(urdf_models, name):
    import pinocchio as pin

    model = load_model(urdf_models / name)
    ref = pinocchio_model(model)
    data = ref.createData()
    tip = ref.getFrameId(model.manifest["source"]["tip"])
    for seed in SEEDS:
        q, _, _ = random_state(np.random.default_rng(seed), model.n)
        pin.framesForwardKinematics(ref, data, q)
        expected = np.column_stack([data.oMi[i].translation for i in range(1, ref.njoints)]
                                   + [data.oMf[tip].translation])
        P = np.asarray(model.functions["points"](q, model.p))
        assert P.shape == (3, model.n + 1)
        np.testing.assert_allclose(P, expected, rtol=0, atol=1e-12)

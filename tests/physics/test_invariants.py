"""Physical invariants of the generated models at seeded random states."""
import casadi as ca
import numpy as np
import pytest

from sim.engine.integrators import rk4_step
from tests.conftest import SEEDS, random_state


@pytest.mark.parametrize("seed", SEEDS)
def test_mass_matrix_symmetric_positive_definite(model, seed):
    q, _, _ = random_state(np.random.default_rng(seed), model.n)
    M = model.M(q)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14)
    assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("seed", SEEDS)
def test_mdot_minus_two_c_is_skew(model, seed):
    q, dq, _ = random_state(np.random.default_rng(seed), model.n)
    qs = ca.SX.sym("q", model.n)
    Msym = model.functions["M"](qs, model.p)
    Mdot = ca.Function("Mdot", [qs], [ca.jtimes(ca.vec(Msym), qs, ca.DM(dq))])
    N = np.asarray(Mdot(q)).reshape(model.n, model.n, order="F") - 2 * model.C(q, dq)
    np.testing.assert_allclose(N, -N.T, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_jacobians_match_central_differences(model, seed):
    rng = np.random.default_rng(seed)
    q, dq, u = random_state(rng, model.n)
    x = np.concatenate([q, dq])
    h = 1e-6
    A_fd = np.column_stack([(model.f(x + h * e, u) - model.f(x - h * e, u)) / (2 * h)
                            for e in np.eye(x.size)])
    B_fd = np.column_stack([(model.f(x, u + h * e) - model.f(x, u - h * e)) / (2 * h)
                            for e in np.eye(u.size)])
    scale = max(1.0, np.abs(A_fd).max())
    np.testing.assert_allclose(model.A(x, u), A_fd, atol=1e-6 * scale)
    np.testing.assert_allclose(model.B(x, u), B_fd, atol=1e-6 * max(1.0, np.abs(B_fd).max()))


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_energy_conserved_without_torque(model, seed):
    """RK4 at dt = 0.1 ms for 5 s from a random state: relative energy drift < 1e-9."""
    q, dq, _ = random_state(np.random.default_rng(seed), model.n)
    dt, steps = 1e-4, 50_000
    xs = ca.SX.sym("x", 2 * model.n)
    zero = ca.DM.zeros(model.n)
    f = model.functions["f"]
    step = ca.Function("step", [xs], [rk4_step(lambda _t, z, w: f(z, w, model.p), xs, zero, dt)])
    x_end = np.asarray(step.mapaccum("run", steps)(np.concatenate([q, dq])))[:, -1]
    e0 = sum(model.energy(np.concatenate([q, dq])))
    e1 = sum(model.energy(x_end))
    kinetic0 = model.energy(np.concatenate([q, dq]))[0]
    assert abs(e1 - e0) / max(abs(e0), kinetic0) < 1e-9, (e0, e1)

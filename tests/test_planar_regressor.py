"""The planar arms' regressor (issue 21: "for any model derived from a URDF (and the planar
arms)"): ``Y pi(p)`` is each committed planar model's inverse dynamics at random states and
parameters; ``Y`` and ``pi`` equal those the URDF path's Newton-Euler regressor derives from
the arm's own URDF (``source.urdf``, :func:`derive.planar.urdf.planar_urdf`), an independent
derivation in the same frames; and the base parameters number the rank an SVD finds.
"""
import numpy as np
import pytest

from derive.codegen.chain import write_urdf_model
from derive.planar.urdf import planar_urdf
from sim.core.model import load_model, model_folder
from sim.identification.base import base_parameters, random_states
from sim.identification.regressor import regressor_of

PLANAR = ("arm2", "arm3", "arm2_hanging", "arm2_upright")
STATES = 1000


def _states(n: int, count: int, seed: int):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.uniform(-3, 3, (count, n)),
            rng.uniform(-20, 20, (count, n)))


def _relative(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("name", PLANAR)
def test_regressor_times_nominal_is_inverse_dynamics(name):
    """At 1,000 states, for the default parameters and for 20 random ones (masses, lengths,
    payload): ``Y(q, dq, ddq, p) pi(p) = M ddq + V + G``."""
    base_model = load_model(name)
    rng = np.random.default_rng(11)
    n = base_model.n
    for trial in range(21):
        model = base_model
        if trial:
            model = base_model.with_parameters(
                {**{f"m{i}": rng.uniform(0.3, 3) for i in range(1, n + 1)},
                 **{f"l{i}": rng.uniform(0.2, 1) for i in range(1, n + 1)},
                 "mp": rng.uniform(0, 2)})
        q, dq, ddq = _states(n, STATES if trial == 0 else 50, seed=trial)
        regressor = regressor_of(model)
        ours = regressor.torques(regressor.nominal, q, dq, ddq)
        inverse = np.array([model.M(a) @ c + model.V(a, b) + model.G(a)
                            for a, b, c in zip(q, dq, ddq)])
        err = _relative(ours, inverse)
        assert err <= 1e-9, f"{name} trial {trial}: relative error {err:.3g}"


@pytest.mark.parametrize("name", PLANAR)
def test_regressor_equals_the_newton_euler_regressor_of_its_urdf(name, tmp_path):
    """The folder's ``source.urdf`` is the arm's URDF; derived as a chain, its ``Y`` (all
    13 n columns) and ``pi`` equal the planar model's."""
    model = load_model(name)
    n = model.n
    text = (model_folder(name) / "source.urdf").read_text()
    assert text == planar_urdf(n, {p: v for p, v in zip(model.parameter_names, model.p)},
                               name=f"planar{n}", q1_zero=model.manifest["q1_zero"])
    (tmp_path / "arm.urdf").write_text(text)
    write_urdf_model(tmp_path / "arm.urdf", tmp_path / "chain")
    chain = load_model(tmp_path / "chain")
    q, dq, ddq = _states(n, 200, seed=3)
    ours, theirs = regressor_of(model), regressor_of(chain)
    err = _relative(ours.samples(q, dq, ddq), theirs.samples(q, dq, ddq))
    assert err <= 1e-12, f"{name}: Y differs from the chain's by {err:.3g}"
    np.testing.assert_allclose(ours.nominal, theirs.nominal, rtol=1e-14, atol=1e-15)
    assert ours.names == theirs.names and ours.units == theirs.units


@pytest.mark.parametrize("name", PLANAR)
def test_base_parameter_count_equals_the_svd_rank(name):
    regressor = regressor_of(load_model(name))
    base = base_parameters(regressor)
    W = regressor.stacked(*random_states(regressor.model, 300, seed=99))
    assert base.rank == np.linalg.matrix_rank(W)
    # per link m, mcx, mcz, Iyy reach the torques and joint 1's armature only as Iyy_1 + ia_1
    # (a 2-link arm: 6 inertial combinations, and b, fc of both joints and ia_2)
    if regressor.n == 2:
        assert base.rank == 11

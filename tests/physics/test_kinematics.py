"""The drawn chain ``points(q, p)`` is the chain the dynamics move.

Checked on every generated model through its own energy: a tip payload ``mp`` adds
``mp g h_tip`` to the potential energy and ``mp |v_tip|^2 / 2`` to the kinetic energy, so
the last point's height along "up" and its velocity (by finite differences of ``points``)
must reproduce those differences. "Up" is found from the data (planar arms: +y; spatial
ones: +z), so the test holds for any model with a payload parameter.
"""
import numpy as np
import pytest

from tests.conftest import SEEDS, random_state


def _payload_model(model, mp: float):
    kinds = dict(zip(model.parameter_names, model.parameter_kinds))
    (name,) = [k for k, kind in kinds.items() if kind == "payload"]
    return model.with_parameters({name: mp})


def _gravity(model) -> float:
    (g,) = [v for v, kind in zip(model.p, model.parameter_kinds) if kind == "gravity"]
    return float(g)


@pytest.mark.parametrize("seed", SEEDS)
def test_chain_is_rigid_and_starts_at_the_base(model, seed):
    rng = np.random.default_rng(seed)
    shapes = [model.points(random_state(rng, model.n)[0]) for _ in range(4)]
    for P in shapes:
        assert P.shape == (3, model.n + 1)
        np.testing.assert_array_equal(P[:, 0], 0.0)
    lengths = [np.linalg.norm(np.diff(P, axis=1), axis=0) for P in shapes]
    for other in lengths[1:]:
        np.testing.assert_allclose(other, lengths[0], rtol=0, atol=1e-13)


def test_planar_segments_are_the_link_lengths(model):
    lengths = [v for v, kind in zip(model.p, model.parameter_kinds) if kind == "length"]
    if len(lengths) != model.n:
        pytest.skip(f"{model.name} is not a planar chain of rods with length parameters")
    P = model.points(np.linspace(-1, 1, model.n))
    np.testing.assert_allclose(np.linalg.norm(np.diff(P, axis=1), axis=0), lengths, atol=1e-14)
    np.testing.assert_array_equal(P[2], 0.0)  # the x-y plane


def test_tip_height_is_where_the_payload_energy_says(model):
    """(P(mp = 1) - P(mp = 0)) / g = up . tip, with one unit vector ``up`` for every q."""
    rng = np.random.default_rng(5)
    loaded, bare, g = _payload_model(model, 1.0), _payload_model(model, 0.0), _gravity(model)
    tips, heights = [], []
    for _ in range(12):
        q = random_state(rng, model.n)[0]
        x = np.concatenate([q, np.zeros(model.n)])
        heights.append((loaded.energy(x)[1] - bare.energy(x)[1]) / g)
        tips.append(bare.points(q)[:, -1])
    up, *_ = np.linalg.lstsq(np.array(tips), np.array(heights), rcond=None)
    np.testing.assert_allclose(np.array(tips) @ up, heights, atol=1e-12)
    assert np.linalg.norm(up) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_tip_velocity_is_where_the_payload_energy_says(model, seed):
    """T(mp = 1) - T(mp = 0) = |J_tip dq|^2 / 2, with J_tip by central differences of points."""
    q, dq, _ = random_state(np.random.default_rng(seed), model.n)
    loaded, bare = _payload_model(model, 1.0), _payload_model(model, 0.0)
    x = np.concatenate([q, dq])
    h = 1e-6
    J = np.column_stack([(bare.points(q + h * e)[:, -1] - bare.points(q - h * e)[:, -1]) / (2 * h)
                         for e in np.eye(model.n)])
    kinetic = loaded.energy(x)[0] - bare.energy(x)[0]
    assert kinetic == pytest.approx(0.5 * np.sum((J @ dq) ** 2), rel=1e-8)

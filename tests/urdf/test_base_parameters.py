"""Base parameters of UR5 and Panda: the count is the rank an independent SVD finds, and
``W pi = W_b (B pi)`` at states the QR never saw."""
import numpy as np

from sim.identification.base import base_parameters, random_states
from sim.identification.regressor import regressor_of


def test_count_equals_the_svd_rank(real_arm):
    regressor = regressor_of(real_arm)
    base = base_parameters(regressor)
    W = regressor.stacked(*random_states(real_arm, 300, seed=99))
    assert base.rank == np.linalg.matrix_rank(W), real_arm.name
    assert base.rank < regressor.size


def test_the_map_reproduces_the_torques(real_arm):
    regressor = regressor_of(real_arm)
    base = base_parameters(regressor)
    rng = np.random.default_rng(3)
    pi = regressor.nominal + rng.normal(0, 0.1, regressor.size)
    q, dq, ddq = random_states(real_arm, 50, seed=4)
    W = regressor.stacked(q, dq, ddq)
    tau = W @ pi
    np.testing.assert_allclose(W[:, base.independent] @ base.of(pi), tau,
                               atol=1e-9 * np.abs(tau).max())


def test_combinations_read_as_sums_of_standard_parameters(real_arm):
    base = base_parameters(regressor_of(real_arm))
    texts = base.combinations()
    assert len(texts) == base.rank
    assert all(text and not text.startswith("+") for text in texts)
    # the first body's mass never moves a joint; the first joint's friction always does
    assert not any(t.split()[0] == "m_1" for t in texts)
    assert "b_1" in texts and "fc_1" in texts

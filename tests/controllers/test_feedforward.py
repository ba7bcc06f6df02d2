"""The fair-comparison feedforward (sim.controllers.model_terms): what each law lacks, added."""
import casadi as ca
import numpy as np
import pytest

from sim.controllers.base import ReferenceSample
from sim.controllers.model_terms import WithFeedforward, with_feedforward
from sim.studies.common.runs import design_controller

RNG = np.random.default_rng(11)


def _evaluate(ctl, x, xi, ref):
    return np.asarray(ca.evalf(ctl.output(ca.DM(x), ca.DM(xi), ref))).ravel()


def _point(n, n_xi):
    x, xi = RNG.normal(size=2 * n), RNG.normal(size=n_xi)
    ref = ReferenceSample(*(ca.DM(RNG.normal(size=n)) for _ in range(3)))
    return x, xi, ref


def test_laws_that_carry_the_terms_are_left_alone(arm2):
    for law in ("ismc",):
        ctl = design_controller(law, arm2)
        assert with_feedforward(ctl, "gravity", arm2) is ctl
        assert with_feedforward(ctl, "inverse-dynamics", arm2) is ctl
    lqrt = design_controller("lqrt", arm2)
    assert with_feedforward(lqrt, "as-designed", arm2) is lqrt
    with pytest.raises(ValueError, match="choose from"):
        with_feedforward(lqrt, "everything", arm2)


def test_gravity_adds_g_at_the_measured_state(arm2):
    lqrt = design_controller("lqrt", arm2)
    fed = design_controller("lqrt", arm2, feedforward="gravity")
    assert isinstance(fed, WithFeedforward) and fed.missing == {"G", "F"}
    x, xi, ref = _point(2, lqrt.n_states)
    np.testing.assert_allclose(_evaluate(fed, x, xi, ref),
                               _evaluate(lqrt, x, xi, ref) + arm2.G(x[:2]), rtol=1e-13)


def test_inverse_dynamics_adds_the_references_missing_terms(arm2):
    oismc = design_controller("oismc", arm2)
    fed = design_controller("oismc", arm2, feedforward="inverse-dynamics")
    x, xi, ref = _point(2, oismc.n_states)
    q_r, dq_r, ddq_r = (np.asarray(v).ravel() for v in (ref.q, ref.dq, ref.ddq))
    tau_ff = arm2.M(q_r) @ ddq_r + arm2.V(q_r, dq_r) + arm2.G(q_r)
    np.testing.assert_allclose(_evaluate(fed, x, xi, ref), _evaluate(oismc, x, xi, ref) + tau_ff,
                               rtol=1e-12)
    assert fed.model_terms == {"M", "V", "G", "F"}


def test_copies_with_other_gains_keep_the_feedforward(arm2):
    fed = design_controller("oismc", arm2, feedforward="gravity")
    twin, theta = fed.with_symbolic_gains()
    assert isinstance(twin, WithFeedforward) and theta.numel() == fed.gain_vector().size
    x, xi, ref = _point(2, fed.n_states)
    f = ca.Function("u", [theta], [twin.output(ca.DM(x), ca.DM(xi), ref)])
    np.testing.assert_allclose(np.asarray(f(fed.gain_vector())).ravel(), _evaluate(fed, x, xi, ref),
                               rtol=1e-13)
    doubled = fed.with_gains(delta=2 * fed.gains["delta"])
    assert isinstance(doubled, WithFeedforward) and np.all(doubled.gains["delta"] == 10.0)
    # the stability check linearises what the law offers: OISMC's smooth part, plus the term
    assert hasattr(fed, "linear_output")
    lqrt = design_controller("lqrt", arm2, feedforward="gravity")  # as printed: the law itself
    x, xi, ref = _point(2, lqrt.n_states)
    np.testing.assert_array_equal(
        np.asarray(ca.evalf(lqrt.linear_output(ca.DM(x), ca.DM(xi), ref))).ravel(),
        _evaluate(lqrt, x, xi, ref))


def test_compare_records_it_and_does_not_judge_the_claims(tmp_path, capsys):
    import json

    from sim.compare import main

    assert main(["--feedforward", "gravity", "--duration", "0.2", "--case", "I", "--no-plots",
                 "--out", str(tmp_path / "r")]) == 0
    data = json.loads((tmp_path / "r" / "results.json").read_text())
    assert data["config"]["feedforward"] == "gravity" and data["claims"] == []
    assert "feedforward 'gravity'" in data["claims_not_evaluated"]
    with pytest.raises(SystemExit) as exit_:
        main(["--feedforward", "all", "--out", str(tmp_path / "x")])
    assert exit_.value.code == 2 and "--feedforward" in capsys.readouterr().err

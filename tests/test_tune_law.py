"""``armctl tune --controller NAME``: any law's design, for least energy at its own accuracy."""
import json

import numpy as np
import pytest

from sim.core.model import load_model
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller
from sim.studies.tuning.law_problem import LawTuningProblem, tunable_fields
from sim.studies.tuning.run import run, tracking_cost
from sim.studies.tuning.spec import TuningSpec

PAPER = resolve_reading("paper")
SHORT = SimulationSettings(dt=1e-4, duration=0.5)


@pytest.fixture(scope="module")
def arm2():
    return load_model("arm2")


def test_every_law_declares_what_it_tunes(arm2):
    from sim.controllers import names
    from sim.studies.common.runs import controller_settings

    for name in names():
        fields = tunable_fields(name, controller_settings(name, PAPER))
        assert fields, name
        assert all(lo < 0 < hi for lo, hi in fields.values()), name


def test_a_candidate_is_the_law_designed_again_and_run(arm2):
    """The problem's costs at x equal a separate design and run with the scaled settings."""
    problem = LawTuningProblem(arm2, PAPER, SHORT, "ismc")
    x = np.array([0.1, -0.2, -0.5])
    objective, violations = problem.evaluate(x)
    ctl = design_controller("ismc", arm2, PAPER, alpha1=13.0 * 10 ** 0.1,
                            alpha2=13.0 * 10 ** -0.2, delta=5.0 * 10 ** -0.5)
    mse, eci = tracking_cost(Simulator(arm2, ctl, SHORT), problem.cases)
    np.testing.assert_allclose(objective, eci.sum(), rtol=1e-9)
    bound = 1.05 * problem.default_mse.sum(axis=1)
    np.testing.assert_allclose(violations, mse[0].sum(axis=1) / bound - 1, rtol=1e-9)
    f0, v0 = problem.evaluate(np.zeros(3))
    assert np.all(v0 < 0) and f0 == pytest.approx(problem.default_eci.sum(), rel=1e-12)


def test_a_looser_tracking_bound_buys_energy(arm2, tmp_path):
    spec = TuningSpec(controller="ismc", maxiter=3, popsize=2, duration=0.5, samples=2,
                      mse_tolerance=1.0)
    result = run(spec, model=arm2)
    assert result.feasible and result.saving_percent["vs_default"] > 5
    tuned, default = result.nominal["ismc_tuned"], result.nominal["ismc_default"]
    assert np.all(np.sum(tuned["mse"], axis=1) <= 2.0 * np.sum(default["mse"], axis=1))
    data = json.loads((result.write(tmp_path)).read_text())
    assert data["config"]["controller"] == "ismc" and "alpha1" in data["config"]["search"]
    assert set(data["weights"]) == {"alpha1", "alpha2", "delta"}


def test_the_command_takes_a_registered_law_only(tmp_path, capsys):
    from sim.tune import main

    with pytest.raises(SystemExit) as exit_:
        main(["--controller", "pid", "--out", str(tmp_path / "t")])
    assert exit_.value.code == 2 and "--controller" in capsys.readouterr().err
    assert main(["--controller", "computed_torque", "--maxiter", "1", "--popsize", "1",
                 "--duration", "0.2", "--samples", "0", "--no-plots", "--quiet",
                 "--out", str(tmp_path / "t")]) == 0
    assert "tuned computed_torque" in capsys.readouterr().out

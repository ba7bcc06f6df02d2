"""The tuner: its optimiser on a known problem, and its constraint on a short real tune."""
import numpy as np
import pytest

from sim.core.model import load_model
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.readings import resolve_reading
from sim.studies.tuning.optimiser import optimise
from sim.studies.tuning.run import OISMCTuningProblem
from sim.tune import main


def test_optimiser_finds_constrained_quadratic_optimum():
    """min (x-2)^2 + (y+1)^2 s.t. x + y >= 2: optimum (2.5, -0.5), value 0.5."""
    calls = []

    def evaluate(z):
        calls.append(z)
        x, y = z
        return (x - 2) ** 2 + (y + 1) ** 2, np.array([2 - x - y])

    result = optimise(evaluate, [(-5, 5), (-5, 5)], seed=1, maxiter=150, popsize=15)
    np.testing.assert_allclose(result.x, [2.5, -0.5], atol=2e-2)
    assert result.objective == pytest.approx(0.5, abs=1e-3)
    assert result.x[0] + result.x[1] >= 2  # only feasible points become best
    assert result.evaluations == len({c.tobytes() for c in calls})  # memoised
    assert [h["generation"] for h in result.history] == list(range(1, len(result.history) + 1))


def test_optimiser_reports_infeasible_problem():
    result = optimise(lambda z: (float(z @ z), np.array([1.0])), [(-1, 1)], seed=0, maxiter=3, popsize=4)
    assert result.x is None and result.objective == np.inf


def test_tuned_weights_keep_the_mse_constraint(tmp_path):
    """A short tune; its result re-simulated with baked gains keeps MSE <= ISMC's in every case."""
    settings = SimulationSettings(dt=1e-3, duration=1.0)
    model = load_model("arm2")
    reading = resolve_reading("oismc-compensated")
    problem = OISMCTuningProblem(model, reading, settings)
    result = optimise(problem.evaluate, problem.bounds, seed=0, maxiter=3, popsize=4, x0=problem.paper_x)
    assert result.x is not None
    tuned = problem.paper_oismc.with_gain_vector(problem.gains(result.x))
    sim = Simulator(model, tuned, settings, cache=tmp_path)
    for k, case in enumerate(problem.cases):
        traj = sim.simulate(case.x0, reference_input(case))
        q_ref = case.reference_angles(traj.t)
        mse = np.mean((q_ref - traj.q) ** 2, axis=0)
        assert np.all(mse <= problem.ismc_mse[k] * (1 + 1e-9)), (case.name, mse, problem.ismc_mse[k])


def test_perturbed_plants_ranges():
    """The plants of the robustness check: masses and lengths within 20 %, payload 0-1 kg."""
    from sim.studies.common.perturbations import PerturbationSettings, draw_samples

    model = load_model("arm2")
    settings = PerturbationSettings(percent=20, payload=1.0, step_torque=0, sine_torque=0,
                                    noise_torque=0, sigma_q=0, sigma_dq=0)
    P = np.array([s.p for s in draw_samples(model, settings, 500, seed=0)])
    ratio = P[:, :4] / model.p[:4]
    assert ratio.min() >= 0.8 and ratio.max() <= 1.2 and ratio.min() < 0.81 and ratio.max() > 1.19
    assert P[:, 4].min() >= 0 and P[:, 4].max() <= 1.0
    np.testing.assert_array_equal(P[:, 5], 9.81)


def test_cli_rejects_bad_input(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--maxiter", "0", "--out", str(tmp_path)])
    assert exc.value.code == 2 and "--maxiter" in capsys.readouterr().err

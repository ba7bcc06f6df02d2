"""The Monte Carlo study: nominal reproduction, reproducible draws, Dask = local, bad input."""
import json

import numpy as np
import pytest

from sim.core.model import load_model
from sim.engine.layout import DISTURBANCE
from sim.engine.settings import SimulationSettings
from sim.robustness import main
from sim.studies.common.perturbations import (
    PerturbationSettings,
    draw_samples,
    noise_record,
)
from sim.studies.common.readings import resolve_reading
from sim.studies.paper.run import run_study
from sim.studies.robustness.run import run_robustness, summarise_runs
from sim.studies.robustness.spec import RobustnessSpec

SHORT = {"dt": 1e-3, "duration": 1.0}


@pytest.mark.parametrize("lanes", ["exact", "off", "fast"])
def test_zero_perturbation_reproduces_the_nominal_study_exactly(lanes):
    """Bit for bit with exact lanes or no lanes; to rounding with vector math (4 ulp sin/cos)."""
    spec = RobustnessSpec(samples=2, perturbation=PerturbationSettings.none(), lanes=lanes, **SHORT)
    runs = run_robustness(spec, ["I", "II"], ["ismc", "lqrt"])
    nominal = run_study(load_model("arm2"), ["I", "II"], ["ismc", "lqrt"], resolve_reading("paper"),
                        SimulationSettings(**SHORT))
    for r in nominal:
        for sample in runs[r.controller][r.case]:
            if lanes == "fast":
                np.testing.assert_allclose(sample["mse"], r.mse, rtol=1e-12)
                np.testing.assert_allclose(sample["eci"], r.eci, rtol=1e-12)
            else:
                assert sample["mse"] == r.mse and sample["eci"] == r.eci, (r.controller, r.case)


def test_step_torques_switch_on_within_the_run():
    """t_on ~ U(T/10, 9T/10): inside any horizon, and U(1, 9) s at the default 10 s."""
    model = load_model("arm2")
    fields = len(DISTURBANCE.fields)
    t_on = DISTURBANCE.fields.index("t_on")
    for duration in (0.5, 10.0, 200.0):
        samples = draw_samples(model, PerturbationSettings(), 200, seed=5, duration=duration)
        on = np.array([s.d[t_on::fields] for s in samples])
        assert on.min() >= duration / 10 and on.max() <= 9 * duration / 10, duration
        assert on.max() - on.min() > 0.7 * duration  # spread over the window, not clustered
    default = draw_samples(model, PerturbationSettings(), 20, seed=5)
    assert default == draw_samples(model, PerturbationSettings(), 20, seed=5, duration=10.0)


def test_draws_are_reproducible_and_independent_of_chunking():
    model = load_model("arm2")
    a = draw_samples(model, PerturbationSettings(), 6, seed=11)
    b = draw_samples(model, PerturbationSettings(), 6, seed=11)
    assert [s.as_dict() for s in a] == [s.as_dict() for s in b]
    assert draw_samples(model, PerturbationSettings(), 9, seed=11)[:6] == a  # more samples, same first six
    assert a != draw_samples(model, PerturbationSettings(), 6, seed=12)
    w1 = noise_record(PerturbationSettings(), a[0].noise_seed, 1000, 2, 1e-3)
    np.testing.assert_array_equal(w1, noise_record(PerturbationSettings(), a[0].noise_seed, 1000, 2, 1e-3))
    spec = RobustnessSpec(samples=5, seed=3, **SHORT)
    whole = run_robustness(spec, ["III"], ["oismc"], chunk=5)
    split = run_robustness(spec, ["III"], ["oismc"], chunk=2, threads=1)
    assert whole == split


def test_noise_statistics():
    settings = PerturbationSettings(sigma_q=0.01, sigma_dq=0.1, noise_torque=2.0, noise_cutoff_hz=5.0)
    w = noise_record(settings, 123, 200_000, 2, 1e-4)
    np.testing.assert_allclose(w[:, :2].std(axis=0), 0.01, rtol=0.02)
    np.testing.assert_allclose(w[:, 2:4].std(axis=0), 0.1, rtol=0.02)
    np.testing.assert_allclose(w[:, 4:].std(axis=0), 2.0, rtol=0.2)  # 20 s of a 5 Hz process
    # low-pass: neighbouring torque samples are almost equal, unlike white noise
    lag1 = np.corrcoef(w[:-1, 4], w[1:, 4])[0, 1]
    assert lag1 == pytest.approx(np.exp(-2 * np.pi * 5 * 1e-4), abs=1e-3)


def test_dask_cluster_gives_the_local_results():
    distributed = pytest.importorskip("distributed")
    spec = RobustnessSpec(samples=4, seed=5, **SHORT)
    local = run_robustness(spec, ["I"], ["ismc", "lqrt"], chunk=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = run_robustness(spec, ["I"], ["ismc", "lqrt"], chunk=2,
                                scheduler=cluster.scheduler_address)
    assert remote == local


def test_diverged_samples_are_kept_and_counted():
    # an OISMC reading that diverges: every sample must be recorded as diverged
    spec = RobustnessSpec(samples=3, reading="oismc-eq9-sign", **SHORT)
    runs = run_robustness(spec, ["I"], ["oismc"])
    assert len(runs["oismc"]["I"]) == 3
    assert all(s["diverged"] and s["diverged_at"] > 0 for s in runs["oismc"]["I"])
    (row,) = summarise_runs(runs)
    assert row["diverged"] == 3 and row["samples"] == 3


def test_cli_writes_every_sample(tmp_path, capsys):
    assert main(["--samples", "3", "--duration", "0.5", "--dt", "1e-3", "--case", "I",
                 "--controller", "ismc", "oismc", "--phi", "0.01", "0.1", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "robustness.json").read_text())
    assert len(data["samples"]) == 3 and set(data["samples"][0]) == {"index", "p", "d", "noise_seed"}
    assert len(data["runs"]["ismc"]["I"]) == 3
    assert [r["phi"] for r in data["phi_sweep"]["ismc"]] == [0.0, 0.01, 0.1]
    for name in ("fig_robustness_boxplots.png", "fig_boundary_layer_sweep.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    out = capsys.readouterr().out
    assert "median [5 %, 95 %]" in out and "Boundary layer" in out


@pytest.mark.parametrize("argv, needle", [
    (["--sigma-q=-0.1"], "--sigma-q: -0.1 must be >= 0"),
    (["--percent", "100"], "--percent: 100.0 must be in [0, 100)"),
    (["--payload=-1"], "--payload: -1.0 must be >= 0"),
    (["--samples", "0"], "--samples: 0 must be >= 1"),
    (["--phi", "0"], "--phi: every boundary layer must be finite and > 0"),
])
def test_bad_input_exits_2(argv, needle, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(tmp_path)])
    assert exc.value.code == 2 and needle in capsys.readouterr().err

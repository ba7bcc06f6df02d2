"""`python -m sim.hardware` and its study: shipped profiles, gravity-holding torque, sweeps,
claims under hardware, determinism and bad input."""
import json
import math

import numpy as np
import pytest

from sim.core.scenarios import STEP_HEIGHT, paper_cases
from sim.engine.hardware import PROFILES_DIR, HardwareProfile, load_profile
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.hardware import main
from sim.studies.common.gravity_floor import gravity_holding_torque
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller
from sim.studies.hardware import run as hardware_study
from sim.studies.hardware.run import (
    DEFAULT_PROFILES,
    HardwareStudySpec,
    Sweeps,
    holding_torque,
    run_hardware_study,
    sweep_conditions,
)
from sim.studies.paper.run import run_study

SHORT = ["--duration", "0.3", "--dt", "1e-3"]
SMALL = ["--torque-factors", "1.5", "--periods", "2e-3", "--delays", "0", "1",
         "--encoder-bits", "12", "--friction-factors", "2", "--phi", "0.1"]
PROFILES = sorted(PROFILES_DIR.glob("*.toml"))


@pytest.fixture(scope="module")
def short_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("hardware")
    assert main([*SHORT, *SMALL, "--out", str(out)]) == 0
    return out, json.loads((out / "hardware.json").read_text())


# --- the shipped profiles ---------------------------------------------------------------------

def test_three_profiles_are_shipped():
    assert {p.stem for p in PROFILES} >= {"ideal", "lab_2dof", "strict"}
    assert all(p.exists() for p in DEFAULT_PROFILES)


@pytest.mark.parametrize("path", PROFILES, ids=lambda p: p.stem)
def test_every_shipped_profile_loads_and_runs_on_every_model(path, model):
    """Each profile fits arm2 and arm3 at the study's step, and a run under it completes (a
    profile that takes the drives' limits from the model is for arms that state them)."""
    profile = load_profile(path)
    if profile.torque_limit == "model" and not np.isfinite(model.limits.effort).any():
        pytest.skip(f"{path.name} takes the drives' limits from the model; {model.name} has none")
    profile.check(model.n, 1e-4)
    lqrt = design_controller("lqrt", model, resolve_reading("paper"))
    settings = SimulationSettings(dt=1e-3, duration=0.5)
    case = paper_cases(model.n)["I"]
    traj = Simulator(model, lqrt, settings, hardware=profile).simulate(case.x0, reference_input(case))
    ideal = Simulator(model, lqrt, settings).simulate(case.x0, reference_input(case))
    assert traj.status.completed
    if profile.is_ideal:
        np.testing.assert_array_equal(traj.x, ideal.x)  # bit for bit the run without a profile
        np.testing.assert_array_equal(traj.u, ideal.u)
    else:
        assert not np.array_equal(traj.u, ideal.u), "the profile changed nothing"
        if profile.torque_limit is not None:
            limit = (model.limits.effort if profile.torque_limit == "model"
                     else profile.torque_limit)
            assert np.all(np.abs(traj.u) <= limit)


def test_every_profile_entry_is_documented():
    """Every key set in a shipped profile has a comment line right above it."""
    for path in PROFILES:
        lines = path.read_text().splitlines()
        assert lines[0].startswith("#"), path
        for i, line in enumerate(lines):
            if "=" in line and not line.startswith("#"):
                assert lines[i - 1].startswith("#"), f"{path.name}: {line} has no comment"


# --- the gravity-holding torque ---------------------------------------------------------------

def test_gravity_holding_torque_closed_form(arm2):
    """Appendix I's G along each reference: with a = (m1/2 + m2) g l1, b = m2 g l2 / 2 and the
    height c = 0.7854, max |G| is (a cos c + b cos 2c, b |cos 2c|) in Case I,
    (a cos c + b, b) in Case II (q2 = c sin t reaches -c, so q1 + q2 = 0) and
    (sqrt((a + b cos c)^2 + (b sin c)^2), b) in Case III (q1 = c sin t sweeps the maximiser)."""
    m1, m2, l1, l2, _, g = arm2.p
    a, b, c = (m1 / 2 + m2) * g * l1, m2 * g * l2 / 2, STEP_HEIGHT
    expected = {"I": [a * math.cos(c) + b * math.cos(2 * c), b * abs(math.cos(2 * c))],
                "II": [a * math.cos(c) + b, b],
                "III": [math.hypot(a + b * math.cos(c), b * math.sin(c)), b]}
    settings = SimulationSettings(dt=1e-4, duration=10.0)
    tau = holding_torque(arm2, ["I", "II", "III"], settings)
    for case, values in expected.items():
        np.testing.assert_allclose(tau["per_case"][case], values, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(tau["max"], [expected["III"][0], b], rtol=1e-7)


def test_gravity_holding_torque_is_the_sampled_maximum(model):
    """On every model: the compiled loop's maximum equals max |G| of the model evaluated at
    the sampled reference (k = 0..N-1)."""
    settings = SimulationSettings(dt=1e-2, duration=10.0)
    for case in paper_cases(model.n).values():
        t = settings.dt * np.arange(settings.steps)
        G = np.array([model.G(q) for q in case.reference_angles(t)])
        np.testing.assert_allclose(gravity_holding_torque(model, case, settings),
                                   np.abs(G).max(axis=0), rtol=1e-12, atol=1e-14)


# --- the sweeps -------------------------------------------------------------------------------

def test_sweeps_take_their_companions_from_the_lab_profile():
    lab = HardwareProfile(period=2e-3, rate_filter_hz=80.0, viscous=(0.1, 0.2), coulomb=0.5,
                          torque_limit=9.0)
    sweeps = sweep_conditions(Sweeps(torque_factors=(2.0,), periods=(1e-3,), delays=(0, 3),
                                     encoder_bits=(12,), friction_factors=(0.0, 2.0)),
                              [4.0, 0.0], lab, 1e-4)
    none, doubled = sweeps["torque_limit"]
    assert none.profile.is_ideal
    assert doubled.profile.torque_limit == (8.0, math.inf)  # a joint gravity never loads: unlimited
    assert sweeps["period"][0].profile == HardwareProfile(period=1e-3, source="period 1 ms")
    assert [c.profile.delay for c in sweeps["delay"]] == [0, 3]
    assert all(c.profile.period == 2e-3 and c.profile.torque_limit is None for c in sweeps["delay"])
    exact, coarse = sweeps["encoder"]
    assert exact.profile.encoder_counts is None and coarse.profile.encoder_counts == 4096
    assert coarse.profile.period == 2e-3 and coarse.profile.rate_filter_hz == 80.0
    zero, twice = sweeps["friction"]
    assert twice.profile.viscous == (0.2, 0.4) and twice.profile.coulomb == 1.0
    assert zero.profile.inputs(2, 1e-4).tolist() == HardwareProfile().inputs(2, 1e-4).tolist()
    assert "friction" not in sweep_conditions(Sweeps(), [1.0, 1.0], HardwareProfile(), 1e-4)


def test_every_encoder_point_is_the_same_kind_of_loop_even_without_a_lab_period():
    """A lab profile with no period samples the whole encoder sweep at the step, "exact" too,
    so that the sweep varies quantisation alone (not continuous vs sampled law)."""
    points = sweep_conditions(Sweeps(encoder_bits=(10, 14)), [1.0, 1.0], HardwareProfile(), 1e-4)
    assert [p.profile.period for p in points["encoder"]] == [1e-4] * 3
    assert all(p.profile.sampled for p in points["encoder"])


@pytest.mark.parametrize("field, value", [("delays", (-1,)), ("delays", (1.5,)),
                                          ("encoder_bits", (0,)), ("encoder_bits", (53,)),
                                          ("periods", (0.0,)), ("torque_factors", (math.nan,)),
                                          ("friction_factors", (-1.0,))])
def test_bad_sweeps_are_refused(field, value):
    with pytest.raises(ValueError, match=field):
        Sweeps(**{field: value})


def test_every_structure_compiles_once_per_law(arm2, monkeypatch):
    """All the continuous conditions of a law share one loop, all the sampled ones another."""
    built = []

    class Counting(Simulator):
        def __init__(self, model, controller, *args, **kw):
            built.append((controller, kw["hardware"].sampled))  # held: ids are not reused
            super().__init__(model, controller, *args, **kw)

    monkeypatch.setattr(hardware_study, "Simulator", Counting)
    spec = HardwareStudySpec(controllers=("ismc", "lqrt"), cases=("I",), phis=(),
                             profiles=tuple(load_profile(p) for p in DEFAULT_PROFILES),
                             sweeps=Sweeps(torque_factors=(2.0, 1.5), periods=(1e-3, 2e-3),
                                           delays=(0, 2), encoder_bits=(12, 14),
                                           friction_factors=(1.0,)))
    results = run_hardware_study(arm2, SimulationSettings(dt=1e-3, duration=0.2), spec)
    # ISMC, LQRT and ISMC with a boundary layer (LQRT has none), each continuous and sampled
    assert len({(id(c), sampled) for c, sampled in built}) == len(built) == 6
    conditions = len(results["conditions"]) + sum(len(s["points"]) for s in results["sweeps"].values())
    assert conditions == 3 + 3 + 2 + 2 + 3 + 1


def test_a_diverging_run_is_reported_and_the_others_complete(arm2):
    """LQRT at a 10 ms control period diverges; the message names controller, case, time and
    condition, and every other run completes."""
    spec = HardwareStudySpec(controllers=("ismc", "lqrt"), cases=("I", "III"), phis=(),
                             boundary_layer=0.0,
                             sweeps=Sweeps(torque_factors=(), periods=(1e-2,), delays=(),
                                           encoder_bits=(), friction_factors=()))
    results = run_hardware_study(arm2, SimulationSettings(dt=1e-3, duration=1.0), spec)
    (point,) = results["sweeps"]["period"]["points"]
    assert point["summary"]["paper"]["lqrt"]["diverged"]
    assert not point["summary"]["paper"]["ismc"]["diverged"]
    assert len(results["errors"]) == 2
    for error in results["errors"]:
        assert error.startswith("lqrt diverged in case ") and " at t = " in error
        assert error.endswith("[period: 10 ms]")
    assert point["ranking"]["paper"]["diverged"] == ["lqrt"]
    assert {c["verdict"] for c in point["claims"]["paper"] if c["id"] == "energy-lqrt"} == {"not evaluable"}


# --- the command line, end to end -------------------------------------------------------------

def test_results_layout(short_study):
    out, data = short_study
    assert set(data) >= {"config", "holding_torque", "companions", "readings", "conditions",
                         "sweeps", "phi_sweep", "notes", "errors"}
    assert [c["label"] for c in data["conditions"]] == ["ideal", "lab_2dof", "strict"]
    assert data["config"]["factors"] == ["torque_limit", "period", "delay", "encoder", "friction"]
    assert set(data["sweeps"]) == set(data["config"]["factors"])
    assert [p["label"] for p in data["sweeps"]["torque_limit"]["points"]] == ["none", "1.5x"]
    assert [p["label"] for p in data["sweeps"]["encoder"]["points"]] == ["exact", "12 bit"]
    # the compensated OISMC runs too on the paper's arm (issue 24): only OISMC again
    assert data["config"]["readings"] == ["paper", "boundary-layer", "oismc-compensated"]
    assert data["readings"]["boundary-layer"]["controllers"] == ["ismc", "oismc"]
    assert data["readings"]["oismc-compensated"]["controllers"] == ["oismc"]
    controllers = data["config"]["controllers"]  # by default the paper's laws, then any others
    assert controllers[:3] == ["ismc", "oismc", "lqrt"]
    for point in data["conditions"]:
        assert len(point["runs"]) == 3 * len(controllers) * 3  # cases x controllers x readings
        assert set(point["summary"]["boundary-layer"]) == set(controllers)
        assert len(point["claims"]["paper"]) >= 10
    assert set(data["phi_sweep"]) == {"ideal", "lab_2dof"}


def test_the_ideal_condition_is_the_study_of_sim_compare(short_study, arm2):
    """Bit for bit: the ideal runs are run_study's, the lab runs run_study's under the profile
    (what `sim.compare --hardware profiles/lab_2dof.toml` runs)."""
    _, data = short_study
    settings = SimulationSettings(dt=1e-3, duration=0.3)
    ideal, lab = data["conditions"][0], data["conditions"][1]
    for point, profile in ((ideal, None), (lab, load_profile(DEFAULT_PROFILES[0]))):
        reference = run_study(arm2, ["I", "II", "III"], ["ismc", "oismc", "lqrt"],
                              resolve_reading("paper"), settings, hardware=profile)
        ours = {(r["case"], r["controller"]): r for r in point["runs"] if r["variant"] == "paper"}
        for r in reference:
            assert ours[(r.case, r.controller)]["mse"] == r.mse, (point["label"], r.case, r.controller)
            assert ours[(r.case, r.controller)]["eci"] == r.eci


def test_the_boundary_layer_reading_changes_only_the_switching_laws(short_study):
    _, data = short_study
    for point in data["conditions"]:
        runs = {(r["case"], r["controller"], r["variant"]): r for r in point["runs"]}
        for case in ("I", "II", "III"):
            assert runs[(case, "lqrt", "boundary-layer")]["mse"] == runs[(case, "lqrt", "paper")]["mse"]
        assert any(runs[(case, ctl, "boundary-layer")]["eci"] != runs[(case, ctl, "paper")]["eci"]
                   for case in ("I", "II", "III") for ctl in ("ismc", "oismc")), point["label"]


def test_figures_and_table(short_study, capsys):
    out, _ = short_study
    for name in ["fig_hw_torque_limit.png", "fig_hw_period.png", "fig_hw_delay.png",
                 "fig_hw_encoder.png", "fig_hw_friction.png", "fig_hw_profiles.png",
                 "fig_hw_claims.png", "fig_hw_phi_ideal.png", "fig_hw_phi_lab_2dof.png"]:
        assert (out / name).stat().st_size > 10_000, name


def test_runs_are_deterministic(short_study, tmp_path, capsys):
    out, _ = short_study
    assert main([*SHORT, *SMALL, "--out", str(tmp_path), "--no-plots"]) == 0
    assert (tmp_path / "hardware.json").read_bytes() == (out / "hardware.json").read_bytes()
    printed = capsys.readouterr().out
    assert "The paper's claims by its own criteria" in printed and "Rankings" in printed


def test_another_model_runs_and_a_weak_drive_is_noted(tmp_path, capsys):
    """arm3 with the shipped profiles: no per-n code; strict's 20 N m cannot hold joint 1."""
    assert main(["--model", "arm3", *SHORT, "--controller", "lqrt", "--case", "I", "III",
                 "--torque-factors", "1.25", "--periods", "--delays", "1", "--encoder-bits",
                 "--friction-factors", "--phi", "--out", str(tmp_path), "--no-plots"]) == 0
    data = json.loads((tmp_path / "hardware.json").read_text())
    assert len(data["holding_torque"]["max"]) == 3
    assert all(len(r["mse"]) == 3 for r in data["conditions"][1]["runs"])
    assert any(n.startswith("strict: actuator.torque_limit 20 N m on joint 1") for n in data["notes"])
    assert "strict: actuator.torque_limit" in capsys.readouterr().out


# --- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, needle", [
    (["--periods", "0.00015"], "argument --periods: 0.00015 s must be a whole multiple of --dt"),
    (["--periods", "-0.001"], "argument --periods"),
    (["--periods", "20"], "must not exceed --duration"),
    (["--delays", "-1"], "argument --delays"),
    (["--delays", "1.5"], "argument --delays"),
    (["--encoder-bits", "0"], "argument --encoder-bits"),
    (["--encoder-bits", "60"], "argument --encoder-bits"),
    (["--torque-factors", "0"], "argument --torque-factors"),
    (["--torque-factors", "inf"], "argument --torque-factors"),
    (["--friction-factors", "-0.5"], "argument --friction-factors"),
    (["--friction-factors", "nan"], "argument --friction-factors"),
    (["--phi", "0"], "argument --phi"),
    (["--boundary-layer", "-1"], "argument --boundary-layer"),
    (["--threads", "0"], "argument --threads"),
    (["--lanes", "wide"], "argument --lanes"),
    (["--case", "IV"], "argument --case"),
    (["--controller", "pid"], "argument --controller"),
    (["--duration", "0"], "argument --duration"),
    (["--dt", "abc"], "argument --dt"),
    (["--model", "arm9"], "argument --model"),
    # issue 24: the default profiles' 1 ms period does not suit a 20 ms step; the line named
    # --profiles, which the user did not type
    (["--dt", "0.02"], "argument --dt: the default profile lab_2dof samples its controller "
                       "every 0.001 s, and does not suit --dt 0.02 s"),
    (["--dt", "0.02", "--profiles", "lab_2dof"], "argument --profiles: "),
])
def test_bad_input_exits_2_with_one_line_before_running(argv, needle, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and needle in err, err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text, needle", [
    ("[actuator]\ntorque_limit = [10.0, 5.0, 2.0]\n", "actuator.torque_limit has 3 entries"),
    ("[motor]\nx = 1\n", "unknown section [motor]"),
    ("[controller]\nperiod = 0.00015\n", "controller.period"),
])
def test_a_bad_profile_names_the_flag_and_the_key(text, needle, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SystemExit) as exc:
        main(["--profiles", str(DEFAULT_PROFILES[0]), str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "argument --profiles" in err and needle in err and str(path) in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_lqrt_sampled_stability_limit_explains_its_divergence(arm2):
    """Why LQRT is the one law that diverges at a 10 ms period: its loop at x = 0, with the
    zero-order hold of the sampled law (control.c2d), has spectral radius < 1 up to 4 ms and
    > 1 from 5 ms on; its fastest continuous closed-loop pole has a magnitude of about 401 rad/s."""
    import control

    from sim.controllers.design import augment_with_integrator
    from sim.core.linearisation import operating_point_model

    K = np.asarray(design_controller("lqrt", arm2, resolve_reading("paper")).gains["K"])
    A, B = augment_with_integrator(operating_point_model(arm2, "exact"))
    assert max(abs(np.linalg.eigvals(A - B @ K))) == pytest.approx(400.8, abs=0.1)

    def radius(period):
        sampled = control.c2d(control.ss(A, B, np.eye(A.shape[0]), 0), period, "zoh")
        return max(abs(np.linalg.eigvals(sampled.A - sampled.B @ K)))

    assert radius(4e-3) == pytest.approx(0.99654, abs=1e-5)
    assert radius(5e-3) == pytest.approx(1.0128, abs=1e-4)
    assert radius(1e-2) == pytest.approx(3.043, abs=1e-3)

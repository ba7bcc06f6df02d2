"""Actuators, sensors and sampling in the loop (sim.engine.hardware): each effect, exactly."""
import math

import casadi as ca
import numpy as np
import pytest

from sim.core.scenarios import paper_cases
from sim.engine.hardware import HardwareProfile, HardwareProfileError, load_profile
from sim.engine.integrators import rk4_step
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller

PAPER = resolve_reading("paper")


def _run(model, name, profile, duration=0.5, case="I", dt=1e-3, **kw):
    ctl = design_controller(name, model, PAPER)
    sim = Simulator(model, ctl, SimulationSettings(dt=dt, duration=duration), hardware=profile, **kw)
    sc = paper_cases(model.n)[case]
    return sim.simulate(sc.x0, reference_input(sc))


class Echo:
    """A law whose command is the angle it measures: exposes the sensor path."""

    name, n_states = "echo", 0

    def initial_state(self, x0, ref0):
        return ca.DM.zeros(0)

    def output(self, x, xi, ref):
        return x[: x.numel() // 2]

    def integrand(self, x, xi, ref, u):
        return ca.DM.zeros(0)


def _double_integrator():
    from sim.core.model import Model

    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    f = ca.Function("f", [x, u, p], [ca.vertcat(x[1], u / p[0])], ["x", "u", "p"], ["xdot"])
    return Model(name="double-integrator", n=1, p=np.array([2.0]), functions={"f": f}, manifest={})


def test_ideal_keys_given_explicitly_are_bitwise_the_ideal_run(arm2, tmp_path):
    """Zero friction and an infinite limit go through the runtime inputs: same bits."""
    ideal = _run(arm2, "ismc", None, cache=tmp_path)
    explicit = _run(arm2, "ismc", HardwareProfile(torque_limit=math.inf, viscous=0.0, coulomb=0.0),
                    cache=tmp_path)
    np.testing.assert_array_equal(explicit.x, ideal.x)
    np.testing.assert_array_equal(explicit.u, ideal.u)
    np.testing.assert_array_equal(ideal.u_cmd, ideal.u)  # nothing between command and torque


@pytest.mark.parametrize("name", ["ismc", "lqrt", "oismc"])
def test_torque_limit_bounds_every_applied_torque(arm2, name, tmp_path):
    limit = (6.0, 3.0)
    traj = _run(arm2, name, HardwareProfile(torque_limit=limit), cache=tmp_path)
    assert np.all(np.abs(traj.u) <= np.array(limit))
    assert np.any(np.abs(traj.u_cmd) > np.array(limit)), "the limit was never active"
    np.testing.assert_array_equal(traj.u, np.clip(traj.u_cmd, -np.array(limit), np.array(limit)))


@pytest.mark.parametrize("period_steps", [2, 7, 10])
def test_torque_is_held_over_each_control_period(arm2, period_steps, tmp_path):
    traj = _run(arm2, "ismc", HardwareProfile(period=period_steps * 1e-3), cache=tmp_path)
    blocks = traj.u[: len(traj.u) // period_steps * period_steps].reshape(-1, period_steps, 2)
    np.testing.assert_array_equal(blocks, np.repeat(blocks[:, :1], period_steps, axis=1))
    assert np.any(blocks[1:, 0] != blocks[:-1, 0]), "the torque never changed"


@pytest.mark.parametrize("delay", [1, 2, 3, 5])
def test_a_command_reaches_the_drive_delay_periods_later(arm2, delay, tmp_path):
    m = 4
    traj = _run(arm2, "lqrt", HardwareProfile(period=m * 1e-3, delay=delay), cache=tmp_path)
    lag = delay * m
    np.testing.assert_array_equal(traj.u[:lag], 0.0)  # nothing commanded has arrived yet
    np.testing.assert_array_equal(traj.u[lag:], traj.u_cmd[:-lag])
    assert np.abs(traj.u_cmd[: lag + m]).max() > 0, "nothing was commanded early on"


def test_measured_angles_are_exact_multiples_of_the_encoder_step(tmp_path):
    counts = 4096
    h = 2 * math.pi / counts
    sim = Simulator(_double_integrator(), Echo(), SimulationSettings(dt=1e-3, duration=1.0),
                    hardware=HardwareProfile(encoder_counts=counts), cache=tmp_path)
    traj = sim.simulate([0.3, 0.5], [0, 0, 1, 0])
    measured = traj.u_cmd[:, 0]
    np.testing.assert_array_equal(h * np.round(measured / h), measured)
    assert np.all(np.abs(measured - traj.q[:-1, 0]) <= h / 2 + 1e-15)
    assert len(np.unique(measured)) > 10


def test_rates_come_from_the_filtered_difference_of_measured_angles(tmp_path):
    """With a rate filter the law sees v_j = a v_(j-1) + (1 - a) (q_m,j - q_m,j-1) / P."""
    class RateEcho(Echo):
        def output(self, x, xi, ref):
            return 1e-6 * x[1:]  # the measured rate, scaled to leave the plant almost free

    dt, hz = 1e-3, 50.0
    sim = Simulator(_double_integrator(), RateEcho(), SimulationSettings(dt=dt, duration=0.5),
                    hardware=HardwareProfile(rate_filter_hz=hz), cache=tmp_path)
    traj = sim.simulate([0.0, 1.0], [0, 0, 1, 0])
    v = traj.u_cmd[:, 0] / 1e-6
    a = math.exp(-2 * math.pi * hz * dt)
    q = traj.q[:-1, 0]
    expected = np.empty_like(v)
    expected[0] = 1.0  # the filter starts at the initial rate
    for j in range(1, len(v)):
        expected[j] = a * expected[j - 1] + (1 - a) * (q[j] - q[j - 1]) / dt
    np.testing.assert_allclose(v, expected, rtol=1e-9, atol=1e-9)


def test_friction_never_adds_energy(model, tmp_path):
    """Zero torque, viscous and Coulomb friction: the energy falls at every sample."""
    from tests.test_engine import _Zero

    zero = _Zero()
    zero.output = lambda x, xi, ref: ca.DM.zeros(model.n)
    profile = HardwareProfile(viscous=0.05, coulomb=0.2)
    sim = Simulator(model, zero, SimulationSettings(dt=1e-4, duration=1.0), hardware=profile,
                    cache=tmp_path)
    rng = np.random.default_rng(4)
    x0 = np.concatenate([rng.uniform(-1, 1, model.n), rng.uniform(-3, 3, model.n)])
    traj = sim.simulate(x0, np.zeros(4 * model.n))
    energy = np.array([sum(model.energy(x)) for x in traj.x[::10]])
    assert np.all(np.diff(energy) <= 1e-9 * abs(energy[0]))
    assert energy[-1] < energy[0] - 1e-2, "friction dissipated nothing"


def test_replaying_the_applied_torques_reproduces_the_run(arm2, tmp_path):
    """The logged u is what drove the plant: RK4 of f(x, u_k - tau_f) gives the same states."""
    profile = HardwareProfile(torque_limit=(8.0, 4.0), viscous=(0.05, 0.02), coulomb=(0.2, 0.1),
                              period=2e-3, delay=1, encoder_counts=16384, rate_filter_hz=200.0)
    traj = _run(arm2, "ismc", profile, duration=1.0, cache=tmp_path)
    xs, us = ca.SX.sym("x", 4), ca.SX.sym("u", 2)
    f = arm2.functions["f"]

    def rhs(_t, x, u):
        dq = x[2:]
        return f(x, u - (ca.DM([0.05, 0.02]) * dq + ca.DM([0.2, 0.1]) * ca.sign(dq)), arm2.p)

    step = ca.Function("step", [xs, us], [rk4_step(rhs, xs, us, 1e-3)])
    x = traj.x[0]
    replay = [x]
    for u in traj.u:
        x = np.asarray(step(x, u)).ravel()
        replay.append(x)
    np.testing.assert_allclose(np.array(replay)[:, :2], traj.q, rtol=0, atol=1e-9)


def test_sweeps_over_hardware_never_recompile(arm2, tmp_path):
    ctl = design_controller("lqrt", arm2, PAPER)
    settings = SimulationSettings(dt=1e-3, duration=0.2)
    # the structure: a sampled law (delay line of 3) and plant effects; every number is an input
    sampled = HardwareProfile(period=2e-3, torque_limit=math.inf)
    Simulator(arm2, ctl, settings, hardware=sampled, cache=tmp_path)
    for other in (HardwareProfile(period=5e-3, delay=2, viscous=0.1),
                  HardwareProfile(encoder_counts=1024, coulomb=(0.2, 0.1)),
                  HardwareProfile(torque_limit=3.0, rate_filter_hz=100.0, period=1e-3)):
        assert Simulator(arm2, ctl, settings, hardware=other, cache=tmp_path).cache_hit
    assert not Simulator(arm2, ctl, settings, hardware=HardwareProfile(period=2e-3),
                         cache=tmp_path).cache_hit  # no plant effects: its own, leaner loop


def test_profile_file_round_trip(tmp_path):
    path = tmp_path / "lab.toml"
    path.write_text("[actuator]\ntorque_limit = [20.0, 10.0]\n[plant]\nviscous = 0.05\n"
                    "[controller]\nperiod = 0.001\ndelay = 1\n[sensor]\nencoder_counts = 16384\n")
    profile = load_profile(path)
    profile.check(2, 1e-4)
    assert profile.torque_limit == (20.0, 10.0) and profile.viscous == 0.05
    assert profile.sampled and profile.period_steps(1e-4) == 10
    hw = profile.inputs(2, 1e-4)
    np.testing.assert_allclose(hw[:6], [20, 10, 0.05, 0.05, 0, 0])


@pytest.mark.parametrize("text, needle", [
    ("[motor]\nx = 1\n", "unknown section [motor]"),
    ("[actuator]\nlimit = 3\n", "unknown key actuator.limit"),
    ("[actuator]\ntorque_limit = [1.0, 2.0, 3.0]\n", "actuator.torque_limit has 3 entries; the model has 2"),
    ("[actuator]\ntorque_limit = [0.0, 2.0]\n", "actuator.torque_limit"),
    ("[plant]\nviscous = -0.1\n", "plant.viscous"),
    ("[controller]\nperiod = 0.00015\n", "controller.period = 0.00015 s must be a whole multiple"),
    ("[controller]\ndelay = -1\n", "controller.delay = -1"),
    ("[controller]\ndelay = 1.5\n", "controller.delay = 1.5"),
    ("[sensor]\nencoder_counts = 1000.5\n", "sensor.encoder_counts = 1000.5"),
    ("[sensor]\nrate_filter_hz = 0\n", "sensor.rate_filter_hz = 0"),
    ("[sensor\n", "not a valid TOML file"),
    ("[actuator]\ntorque_limit = 5.0\nmax_velocity = 0\n", "actuator.max_velocity"),
    ("[actuator]\nmax_velocity = 6.0\n", "actuator.max_velocity needs actuator.torque_limit"),
    ("[actuator]\ngear_ratio = -100\n", "actuator.gear_ratio"),
    ("[sensor]\nencoder_side = \"shaft\"\n", "sensor.encoder_side = 'shaft' must be 'joint' or"),
    ("[sensor]\nencoder_counts = 4096\nencoder_side = \"motor\"\n",
     "encoder_side = 'motor' needs actuator.gear_ratio"),
])
def test_bad_profiles_name_the_key(tmp_path, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(HardwareProfileError, match=None) as err:
        load_profile(path).check(2, 1e-4)
    assert needle in str(err.value) and str(path) in str(err.value)
    assert len(str(err.value).splitlines()) == 1


def test_shipped_profiles_load_by_name_and_a_missing_one_lists_them(tmp_path, monkeypatch):
    from sim.engine.hardware import PROFILES_DIR, shipped_profiles

    assert {"ideal", "lab_2dof", "strict"} <= set(shipped_profiles())
    for name in shipped_profiles():
        assert load_profile(name) == load_profile(PROFILES_DIR / f"{name}.toml")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lab_2dof").write_text("[sensor]\nencoder_counts = 1024\n")
    assert load_profile("lab_2dof").encoder_counts == 1024  # an existing path wins over a name
    with pytest.raises(HardwareProfileError) as err:
        load_profile("lab_3dof")
    assert "cannot read the hardware profile" in str(err.value)
    assert ", ".join(shipped_profiles()) in str(err.value)


def test_cli_refuses_a_bad_profile_before_running(tmp_path, capsys):
    from sim.compare import main

    path = tmp_path / "bad.toml"
    path.write_text("[controller]\nperiod = 0.00015\n")
    with pytest.raises(SystemExit) as exc:
        main(["--hardware", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "--hardware" in err and "controller.period" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_per_run_hardware_the_loop_cannot_honour_is_refused(arm2, tmp_path):
    """A delay longer than the compiled delay line, sampled-controller inputs given to a
    continuous loop, a torque limit or friction given to a loop without plant effects, or a
    disturbance given to a loop without one, would be silently ignored: all are refused by
    name."""
    ctl = design_controller("lqrt", arm2, PAPER)
    settings = SimulationSettings(dt=1e-3, duration=0.1)
    case = paper_cases()["I"]
    sampled = Simulator(arm2, ctl, settings, hardware=HardwareProfile(period=2e-3, delay=1),
                        cache=tmp_path)
    long_delay = HardwareProfile(period=2e-3, delay=5).inputs(2, 1e-3)
    with pytest.raises(ValueError, match="delay line holds 0..3"):
        sampled.prepare(case.x0, reference_input(case), hw=long_delay)
    longest = HardwareProfile(period=4e-3, delay=3).inputs(2, 1e-3)  # the line's full length
    traj = sampled.simulate(case.x0, reference_input(case), hw=longest)
    assert np.all(traj.u[:12] == 0) and np.any(traj.u[12:] != 0)
    continuous = Simulator(arm2, ctl, settings, cache=tmp_path)
    for profile in (HardwareProfile(period=2e-3), HardwareProfile(encoder_counts=1024),
                    HardwareProfile(rate_filter_hz=50.0)):
        with pytest.raises(ValueError, match="only a sampled-data loop honours"):
            continuous.prepare(case.x0, reference_input(case), hw=profile.inputs(2, 1e-3))
    limited = HardwareProfile(torque_limit=5.0, viscous=0.1).inputs(2, 1e-3)
    with pytest.raises(ValueError, match=r"hw sets \['viscous', 'torque_limit'\], which only a "
                                         "loop with plant effects honours"):
        continuous.prepare(case.x0, reference_input(case), hw=limited)
    effects = Simulator(arm2, ctl, settings, hardware=HardwareProfile(torque_limit=math.inf),
                        cache=tmp_path)
    assert effects.simulate(case.x0, reference_input(case), hw=limited).status.completed
    with pytest.raises(ValueError, match="needs a Simulator built with disturbance=True"):
        continuous.prepare(case.x0, reference_input(case), d=[1.0, 0, 0, 0, 0, 0, 0, 0])


def test_torque_limit_model_takes_the_urdf_effort_limits(tmp_path):
    """``torque_limit = "model"`` clips every joint at the model's own effort limit; an absent
    key leaves the torque unlimited whatever the model states."""
    import dataclasses

    from sim.core.model import load_model

    arm2 = load_model("arm2")
    effort = np.array([3.0, 1.5])
    limited = dataclasses.replace(arm2, manifest={
        **arm2.manifest, "joints": [{"limit": {"effort": float(e)}} for e in effort]})
    np.testing.assert_array_equal(limited.limits.effort, effort)
    path = tmp_path / "model.toml"
    path.write_text('[actuator]\ntorque_limit = "model"\n')
    profile = load_profile(path)
    clipped = _run(limited, "ismc", profile, cache=tmp_path)
    assert np.abs(clipped.u).max(axis=0).tolist() == effort.tolist()
    free = _run(limited, "ismc", HardwareProfile(), cache=tmp_path)
    assert (np.abs(free.u).max(axis=0) > effort).all()
    with pytest.raises(HardwareProfileError, match="needs the model's effort limits"):
        profile.torque_limits(2)
    path.write_text('[actuator]\ntorque_limit = "urdf"\n')
    with pytest.raises(HardwareProfileError, match="or 'model'"):
        load_profile(path)


# --- the motor's own limits (issue 24) -------------------------------------------------------

def test_the_new_keys_change_nothing_when_absent_or_neutral(arm2, tmp_path):
    """A gear ratio alone, a joint-side encoder and an infinite no-load speed are the profile
    without them, bit for bit (lab_2dof's own keys, with and without them)."""
    lab = load_profile("lab_2dof")
    base = _run(arm2, "ismc", lab, cache=tmp_path)
    fields = {f: getattr(lab, f) for f in ("torque_limit", "viscous", "coulomb", "period",
                                           "delay", "encoder_counts", "rate_filter_hz")}
    same = HardwareProfile(**fields, gear_ratio=100.0, encoder_side="joint", max_velocity=math.inf)
    again = _run(arm2, "ismc", same, cache=tmp_path)
    np.testing.assert_array_equal(again.x, base.x)
    np.testing.assert_array_equal(again.u, base.u)
    assert HardwareProfile(gear_ratio=100.0).is_ideal
    assert lab.as_dict() == load_profile("lab_2dof").as_dict()  # no new key written


def test_a_motor_side_encoder_reads_the_joint_through_the_gear(tmp_path):
    """14 bits on the motor shaft through a 100:1 gear: 2 pi / (16384 * 100) at the joint, about
    20.6 bits, where the same encoder on the joint reads 2 pi / 16384."""
    counts, ratio = 16384, 100.0
    for side, h in (("joint", 2 * math.pi / counts), ("motor", 2 * math.pi / (counts * ratio))):
        profile = HardwareProfile(encoder_counts=counts, encoder_side=side, gear_ratio=ratio)
        sim = Simulator(_double_integrator(), Echo(), SimulationSettings(dt=1e-3, duration=1.0),
                        hardware=profile, cache=tmp_path)
        measured = sim.simulate([0.3, 0.5], [0, 0, 1, 0]).u_cmd[:, 0]
        np.testing.assert_allclose(h * np.round(measured / h), measured, rtol=0, atol=1e-15)
        assert np.abs(measured - sim.simulate([0.3, 0.5], [0, 0, 1, 0]).q[:-1, 0]).max() <= h / 2 + 1e-15
    assert math.log2(counts * ratio) == pytest.approx(20.64, abs=0.01)


def test_the_drive_gives_less_torque_the_faster_it_turns(arm2, tmp_path):
    """max_velocity: tau_avail = tau_max (1 - |dq| / w0) in the direction of motion, tau_max
    against it; every applied torque within the curve at the step's starting speed."""
    limit, w0 = (30.0, 15.0), (2.0, 3.0)
    traj = _run(arm2, "ismc", HardwareProfile(torque_limit=limit, max_velocity=w0), cache=tmp_path)
    dq, u, cmd = traj.dq[:-1], traj.u, traj.u_cmd
    tau, w = np.array(limit), np.array(w0)
    driving = tau * np.maximum(0.0, 1 - np.abs(dq) / w)
    high = np.where(dq > 0, driving, tau)
    low = np.where(dq < 0, driving, tau)
    np.testing.assert_allclose(u, np.clip(cmd, -low, high), rtol=0, atol=1e-12)
    motoring = (np.sign(u) == np.sign(dq)) & (dq != 0)
    assert np.any(motoring & (np.abs(u) < tau - 1e-9) & (np.abs(cmd) > np.abs(u))), \
        "the speed limit never cut a torque below the plain limit"
    plain = _run(arm2, "ismc", HardwareProfile(torque_limit=limit), cache=tmp_path)
    assert not np.array_equal(plain.x, traj.x)


def test_armature_adds_the_rotors_inertia_to_the_plant_alone(arm2, tmp_path):
    """[actuator] armature: the plant's accelerations are those of M(q) + diag(J_a) with
    M ddq = u - V - G, replayed independently from the model's M, V and G; the law's own
    model is the arm's (it does not know the rotors); absent, the run is bit for bit the same."""
    armature = (0.1, 0.05)
    traj = _run(arm2, "ismc", HardwareProfile(armature=armature), duration=0.3, cache=tmp_path)
    M, V, G = (arm2.functions[k] for k in ("M", "V", "G"))
    xs, us = ca.SX.sym("x", 4), ca.SX.sym("u", 2)

    def rhs(_t, x, u):
        q, dq = x[:2], x[2:]
        ddq = ca.solve(M(q, arm2.p) + ca.diag(ca.DM(armature)), u - V(q, dq, arm2.p) - G(q, arm2.p))
        return ca.vertcat(dq, ddq)

    step = ca.Function("step", [xs, us], [rk4_step(rhs, xs, us, 1e-3)])
    x, replay = traj.x[0], [traj.x[0]]
    for u in traj.u:
        x = np.asarray(step(x, u)).ravel()
        replay.append(x)
    np.testing.assert_allclose(np.array(replay)[:, :2], traj.q, rtol=0, atol=1e-9)
    plain = _run(arm2, "ismc", None, duration=0.3, cache=tmp_path)
    assert np.abs(plain.q - traj.q).max() > 1e-3  # the rotors slow the arm
    zero = _run(arm2, "ismc", HardwareProfile(), duration=0.3, cache=tmp_path)
    np.testing.assert_array_equal(zero.x, plain.x)
    with pytest.raises(ValueError, match="armature"):
        ctl = design_controller("ismc", arm2, PAPER)
        sim = Simulator(arm2, ctl, SimulationSettings(dt=1e-3, duration=0.1), cache=tmp_path)
        sc = paper_cases(2)["I"]
        sim.simulate(sc.x0, reference_input(sc), hw=HardwareProfile(armature=armature).inputs(2, 1e-3))

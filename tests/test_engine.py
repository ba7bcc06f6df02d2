"""The compiled closed loop against a plain NumPy RK4 loop, the VM, and its cache."""
import dataclasses

import casadi as ca
import numpy as np
import pytest

from sim.controllers.base import ReferenceSample
from sim.controllers.ismc import ISMCSettings, design_ismc
from sim.controllers.lqrt import LQRTSettings, design_lqrt
from sim.controllers.oismc import OISMCSettings, design_oismc
from sim.core.linearisation import operating_point_model
from sim.core.scenarios import paper_cases
from sim.core.trajectory import (
    RunStatus,
    SimulationDiverged,
    Trajectory,
    first_divergence,
    run_status,
)
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator


def _numpy_reference(model, controller, case, dt, steps, d=None):
    """Plain NumPy RK4 with zero-order hold; the law evaluated by CasADi at each point."""
    n = model.n
    xs, xis, ts = ca.SX.sym("x", 2 * n), ca.SX.sym("xi", controller.n_states), ca.SX.sym("t")
    refs = case.references
    def sample(t):
        return ReferenceSample(
            q=ca.vertcat(*[r.offset + r.amplitude * ca.sin(r.omega * t + r.phase) for r in refs]),
            dq=ca.vertcat(*[r.amplitude * r.omega * ca.cos(r.omega * t + r.phase) for r in refs]),
            ddq=ca.vertcat(*[-r.amplitude * r.omega**2 * ca.sin(r.omega * t + r.phase) for r in refs]))
    us = ca.SX.sym("u", n)
    law = ca.Function("law", [xs, xis, ts], [controller.output(xs, xis, sample(ts))])
    rate = ca.Function("rate", [xs, xis, ts, us], [controller.integrand(xs, xis, sample(ts), us)])
    init = ca.Function("init", [xs], [controller.initial_state(xs, sample(0.0))])
    x = case.x0.copy()
    xi = np.asarray(init(x)).ravel()
    out = [x.copy()]
    for k in range(steps):
        t = k * dt
        u = np.asarray(law(x, xi, t)).ravel()

        def rhs(tau, w):
            xx, ww = w[: 2 * n], w[2 * n:]
            return np.concatenate([model.f(xx, u), np.asarray(rate(xx, ww, t + tau, u)).ravel()])

        w = np.concatenate([x, xi])
        k1 = rhs(0, w)
        k2 = rhs(dt / 2, w + dt / 2 * k1)
        k3 = rhs(dt / 2, w + dt / 2 * k2)
        k4 = rhs(dt, w + dt * k3)
        w = w + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x, xi = w[: 2 * n], w[2 * n:]
        out.append(x.copy())
    return np.array(out)


CONTROLLERS = {
    "lqrt": lambda m: design_lqrt(LQRTSettings(), m, operating_point_model(m)),
    "ismc-boundary-layer": lambda m: design_ismc(ISMCSettings(boundary_layer=0.5), m, operating_point_model(m)),
    "oismc-compensated": lambda m: design_oismc(OISMCSettings(compensation="gravity-coriolis", boundary_layer=0.5),
                                                m, operating_point_model(m)),
}


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@pytest.mark.parametrize("case", ["I", "II"])
def test_engine_equals_numpy_rk4_loop(arm2, name, case, tmp_path):
    """Smooth laws (no sign flips to amplify roundoff): agreement to 1e-9 rad over 0.3 s."""
    ctl = CONTROLLERS[name](arm2)
    settings = SimulationSettings(dt=1e-3, duration=0.3)
    scenario = paper_cases()[case]
    traj = Simulator(arm2, ctl, settings, cache=tmp_path).simulate(scenario.x0, reference_input(scenario))
    ref = _numpy_reference(arm2, ctl, scenario, settings.dt, settings.steps)
    np.testing.assert_allclose(traj.x[:, :2], ref[:, :2], rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.x, ref, rtol=0, atol=1e-8)


def test_sign_law_equals_numpy_loop_before_sliding(arm2, tmp_path):
    """ISMC with sign(s): identical while s keeps its sign (first 0.05 s of Case I)."""
    ctl = design_ismc(ISMCSettings(), arm2, operating_point_model(arm2))
    settings = SimulationSettings(dt=1e-4, duration=0.05)
    case = paper_cases()["I"]
    traj = Simulator(arm2, ctl, settings, cache=tmp_path).simulate(case.x0, reference_input(case))
    ref = _numpy_reference(arm2, ctl, case, settings.dt, settings.steps)
    np.testing.assert_allclose(traj.x[:, :2], ref[:, :2], rtol=0, atol=1e-9)


@pytest.fixture(scope="module")
def ismc(arm2):
    return design_ismc(ISMCSettings(), arm2, operating_point_model(arm2))


def test_compiled_equals_virtual_machine(arm2, ismc, tmp_path):
    settings = SimulationSettings(duration=1.0)
    case = paper_cases()["III"]
    compiled = Simulator(arm2, ismc, settings, cache=tmp_path)
    assert compiled.backend == "compiled" and not compiled.cache_hit
    vm = Simulator(arm2, ismc, settings, mode="vm")
    a = compiled.simulate(case.x0, reference_input(case))
    b = vm.simulate(case.x0, reference_input(case))
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-12)


def test_cache_hit_and_invalidation(arm2, ismc, tmp_path):
    settings = SimulationSettings(duration=0.2)
    assert not Simulator(arm2, ismc, settings, cache=tmp_path).cache_hit
    assert Simulator(arm2, ismc, settings, cache=tmp_path).cache_hit
    other_gain = design_ismc(ISMCSettings(delta=6.0), arm2, operating_point_model(arm2))
    assert not Simulator(arm2, other_gain, settings, cache=tmp_path).cache_hit
    assert not Simulator(arm2, ismc, SimulationSettings(dt=2e-4, duration=0.2), cache=tmp_path).cache_hit
    # another generated model: the plant function f changes (here: its gravity halved)
    x, u, p = ca.SX.sym("x", 4), ca.SX.sym("u", 2), ca.SX.sym("p", 6)
    f = arm2.functions["f"]
    f_other = ca.Function("f", [x, u, p], [f(x, u, ca.vertcat(p[:5], p[5] / 2))], ["x", "u", "p"], ["xdot"])
    other_model = dataclasses.replace(arm2, functions={**arm2.functions, "f": f_other})
    assert not Simulator(other_model, ismc, settings, cache=tmp_path).cache_hit
    assert len(list(tmp_path.glob("*.so"))) == 4


def test_corrupt_cache_entry_is_rebuilt(arm2, ismc, tmp_path):
    settings = SimulationSettings(duration=0.2)
    case = paper_cases()["I"]
    good = Simulator(arm2, ismc, settings, cache=tmp_path).simulate(case.x0, reference_input(case))
    (lib,) = tmp_path.glob("*.so")
    # replaced, not written in place: this process still has the good library mapped
    broken = tmp_path / "broken"
    broken.write_bytes(b"not a shared library")
    broken.replace(lib)
    sim = Simulator(arm2, ismc, settings, cache=tmp_path)
    assert sim.backend == "compiled" and not sim.cache_hit
    np.testing.assert_array_equal(sim.simulate(case.x0, reference_input(case)).x, good.x)
    (meta,) = tmp_path.glob("*.json")
    meta.write_text("{ truncated")
    assert not Simulator(arm2, ismc, settings, cache=tmp_path).cache_hit


def test_fallback_without_compiler(arm2, ismc, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "")
    with pytest.warns(RuntimeWarning, match="no C compiler") as notices:
        sim = Simulator(arm2, ismc, SimulationSettings(duration=0.2), cache=tmp_path)
    assert sim.backend == "vm"
    assert len(notices) == 1 and len(str(notices[0].message).splitlines()) == 1
    assert not list(tmp_path.iterdir())
    case = paper_cases()["I"]
    assert np.isfinite(sim.simulate(case.x0, reference_input(case)).x).all()


def test_batch_equals_single_runs_with_parameters_and_disturbance(arm2, ismc, tmp_path):
    settings = SimulationSettings(duration=0.5)
    sim = Simulator(arm2, ismc, settings, cache=tmp_path, disturbance=True)
    cases = list(paper_cases().values())
    rng = np.random.default_rng(3)
    P = np.tile(arm2.p, (3, 1)) * np.r_[rng.uniform(0.8, 1.2, (3, 4)).T, np.ones((2, 3))].T
    D = np.zeros((3, 8))
    D[1, [0, 1]] = [2.0, 0.1]  # joint 1: 2 N m step at t = 0.1 s
    batch = sim.simulate_batch([c.x0 for c in cases], [reference_input(c) for c in cases], P, D)
    for k, c in enumerate(cases):
        one = sim.simulate(c.x0, reference_input(c), P[k], D[k])
        np.testing.assert_array_equal(batch[k].x, one.x)
    sums = sim.simulate_batch(cases[0].x0, reference_input(cases[0]), P, reduce=lambda k, tr: tr.u.sum())
    assert len(sums) == 3 and len(set(sums)) == 3


def test_step_disturbance_enters_the_plant(arm2, tmp_path):
    """LQRT at rest at the origin: a 1 N m step on joint 2 at 0.1 s changes nothing before it."""
    ctl = design_lqrt(LQRTSettings(), arm2, operating_point_model(arm2))
    sim = Simulator(arm2, ctl, SimulationSettings(dt=1e-3, duration=0.3), cache=tmp_path,
                    disturbance=True)
    x0, r = np.zeros(4), np.zeros(8)
    a = sim.simulate(x0, r)
    b = sim.simulate(x0, r, d=[0, 0, 0, 0, 1.0, 0.1, 0, 0])
    before = a.t <= 0.1  # the step acts from the control instant 0.1 s on
    np.testing.assert_array_equal(a.x[before], b.x[before])
    assert np.abs(a.x[~before] - b.x[~before]).max() > 1e-6


def test_first_divergence():
    t = np.arange(5) * 0.1
    x = np.zeros((5, 4))
    assert first_divergence(t, x, 10.0) is None and run_status(t, x, 10.0).completed
    x[3, 1] = np.nan
    assert first_divergence(t, x, 10.0) == pytest.approx(0.3)
    x[2, 0] = 11.0
    assert first_divergence(t, x, 10.0) == pytest.approx(0.2)
    status = run_status(t, x, 10.0)
    assert not status.completed and status.diverged_at == pytest.approx(0.2)
    traj = Trajectory(t=t, x=x, u=np.zeros((4, 2)), xi=np.zeros((5, 0)), dt=0.1, status=status)
    with pytest.raises(SimulationDiverged) as err:
        traj.require_completed("oismc", "II")
    msg = str(err.value)
    assert "oismc" in msg and "case II" in msg and "t = 0.2000 s" in msg and "above 10" in msg
    ok = Trajectory(t=t, x=np.zeros((5, 4)), u=np.zeros((4, 2)), xi=np.zeros((5, 0)), dt=0.1)
    assert ok.require_completed("oismc", "II") is ok and ok.status == RunStatus()


@pytest.mark.parametrize("kwargs, match", [({"dt": 0.0}, "dt = 0.0"), ({"duration": -1.0}, "duration = -1.0"),
                                          ({"dt": 2.0, "duration": 1.0}, "must not exceed"),
                                          ({"dt": 3e-4, "duration": 1e-3}, "whole multiple"),
                                          ({"dt": float("nan")}, "dt = nan"),
                                          # off the grid by 0.4 steps, far into the run
                                          ({"dt": 1e-4, "duration": 50.00004}, "whole multiple"),
                                          ({"dt": 1e-4, "duration": 1e6 + 4e-5}, "whole multiple")])
def test_settings_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SimulationSettings(**kwargs)


def test_runtime_gains_equal_baked_gains(arm2, tmp_path):
    lin = operating_point_model(arm2)
    settings = SimulationSettings(duration=0.5)
    case = paper_cases()["II"]
    base = design_oismc(OISMCSettings(compensation="gravity-coriolis"), arm2, lin)
    other = design_oismc(OISMCSettings(compensation="gravity-coriolis", q_weight=4.0, delta=3.0), arm2, lin)
    runtime = Simulator(arm2, base, settings, cache=tmp_path, runtime_gains=True)
    assert runtime.backend == "compiled" and not runtime.cache_hit
    # one compiled code for any gains: a controller with other gains hits the cache
    assert Simulator(arm2, other, settings, cache=tmp_path, runtime_gains=True).cache_hit
    for ctl in (base, other):
        baked = Simulator(arm2, ctl, settings, cache=tmp_path).simulate(case.x0, reference_input(case))
        free = runtime.simulate(case.x0, reference_input(case), theta=ctl.gain_vector())
        np.testing.assert_allclose(free.x, baked.x, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="runtime_gains=True"):
        Simulator(arm2, base, settings, cache=tmp_path).simulate(case.x0, reference_input(case),
                                                                 theta=base.gain_vector())


def test_gain_vector_round_trip(arm2):
    ctl = design_oismc(OISMCSettings(), arm2, operating_point_model(arm2))
    theta = ctl.gain_vector()
    assert theta.size == 2 * 4 + 2
    twin = ctl.with_gain_vector(theta * 2)
    np.testing.assert_array_equal(twin.gains["K_o"], 2 * ctl.gains["K_o"])
    np.testing.assert_array_equal(ctl.gains["delta"], [[5.0], [5.0]])  # the original is unchanged
    with pytest.raises(ValueError, match="must have 10 entries"):
        ctl.with_gain_vector(theta[:3])


class _Zero:
    """A controller that applies no torque (to expose the disturbance path)."""

    name, n_states = "zero", 0

    def initial_state(self, x0, ref0):
        return ca.DM.zeros(0)

    def output(self, x, xi, ref):
        return ca.DM.zeros(1)

    def integrand(self, x, xi, ref, u):
        return ca.DM.zeros(0)


def _double_integrator(mass: float):
    """A linear test plant, m q'' = u, posing as a 1-link model."""
    from sim.core.model import Model

    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    f = ca.Function("f", [x, u, p], [ca.vertcat(x[1], u / p[0])], ["x", "u", "p"], ["xdot"])
    return Model(name="double-integrator", n=1, p=np.array([mass]), functions={"f": f}, manifest={})


def test_known_disturbances_on_a_linear_plant_give_closed_forms(tmp_path):
    """m q'' = a [t >= t0] + b sin(w t) + c, from rest: RK4 reproduces the closed form."""
    m, a, t0, b, w, c = 2.0, 3.0, 0.25, 1.5, 4.0, 0.5
    settings = SimulationSettings(dt=1e-3, duration=1.0)
    sim = Simulator(_double_integrator(m), _Zero(), settings, cache=tmp_path, exogenous=True,
                    disturbance=True)
    torque = np.zeros((settings.steps, 3))
    torque[:, 2] = c  # a constant "noise" torque
    traj = sim.simulate([0.0, 0.0], [0, 0, 1, 0], d=[a, t0, b, w], w=torque)
    t = traj.t
    q = (a * np.clip(t - t0, 0, None) ** 2 / 2 + b * (t / w - np.sin(w * t) / w**2) + c * t**2 / 2) / m
    np.testing.assert_allclose(traj.q[:, 0], q, rtol=0, atol=1e-10)


def test_measurement_noise_reaches_only_the_controller(arm2, tmp_path):
    ctl = design_lqrt(LQRTSettings(), arm2, operating_point_model(arm2))
    settings = SimulationSettings(dt=1e-3, duration=0.2)
    case = paper_cases()["I"]
    plain = Simulator(arm2, ctl, settings, cache=tmp_path)
    noisy = Simulator(arm2, ctl, settings, cache=tmp_path, exogenous=True)
    base = plain.simulate(case.x0, reference_input(case))
    np.testing.assert_allclose(noisy.simulate(case.x0, reference_input(case)).x, base.x, atol=1e-12)
    w = np.zeros((settings.steps, 6))
    w[:, 0] = 0.01  # the controller believes q1 is 0.01 rad higher than it is
    shifted = noisy.simulate(case.x0, reference_input(case), w=w)
    K = ctl.gains["K"]
    np.testing.assert_allclose(shifted.u[0], base.u[0] - K[:, 0] * 0.01, rtol=1e-12)
    runs = noisy.simulate_batch(case.x0, reference_input(case), p=np.tile(arm2.p, (2, 1)),
                                w=lambda k: w * k)
    np.testing.assert_allclose(runs[0].x, base.x, atol=1e-12)
    np.testing.assert_array_equal(runs[1].x, shifted.x)


def test_every_output_entry_is_written(arm2, tmp_path, monkeypatch):
    """Structural zeros (ISMC's s_0 = 0 as printed) are written too, not left as garbage."""
    import sim.engine.simulator as simulator

    real_empty = np.empty
    monkeypatch.setattr(simulator.np, "empty", lambda *a, **k: np.full(*a, np.nan, **k))
    ctl = design_ismc(ISMCSettings(), arm2, operating_point_model(arm2))
    traj = Simulator(arm2, ctl, SimulationSettings(duration=0.1), cache=tmp_path).simulate(
        paper_cases()["II"].x0, paper_cases()["II"])
    monkeypatch.setattr(simulator.np, "empty", real_empty)
    assert np.isfinite(traj.x).all() and np.isfinite(traj.xi).all() and np.isfinite(traj.u).all()
    np.testing.assert_array_equal(traj.xi[0], np.zeros(4))


def test_libraries_with_the_same_names_stay_apart(arm2, tmp_path):
    """Two compiled run_ismc (other gains) in one process each compute their own loop."""
    settings = SimulationSettings(duration=0.3)
    case = paper_cases()["I"]
    for delta in (5.0, 6.5):
        ctl = design_ismc(ISMCSettings(delta=delta), arm2, operating_point_model(arm2))
        compiled = Simulator(arm2, ctl, settings, cache=tmp_path)
        vm = Simulator(arm2, ctl, settings, mode="vm")
        np.testing.assert_array_equal(compiled.simulate(case.x0, reference_input(case)).u,
                                      vm.simulate(case.x0, reference_input(case)).u)


def test_with_gains_replaces_named_gains_only(arm2):
    ctl = design_oismc(OISMCSettings(), arm2, operating_point_model(arm2))
    twin = ctl.with_gains(delta=[[1.0], [2.0]])
    np.testing.assert_array_equal(twin.gains["delta"], [[1.0], [2.0]])
    np.testing.assert_array_equal(twin.gains["K_o"], ctl.gains["K_o"])
    with pytest.raises(ValueError, match="gain delta must have shape"):
        ctl.with_gains(delta=[1.0, 2.0, 3.0])


@pytest.mark.parametrize("where", ["/proc/armctl-cache", "file"])
def test_an_unusable_cache_falls_back_with_one_notice(arm2, ismc, tmp_path, where):
    """A cache that cannot be written (virtual file system, a file's name) gives one
    warning and a temporary cache; the run is the same."""
    settings = SimulationSettings(duration=0.1)
    case = paper_cases()["I"]
    good = Simulator(arm2, ismc, settings, cache=tmp_path / "good").simulate(case.x0, reference_input(case))
    bad = tmp_path / "file" if where == "file" else where
    if where == "file":
        bad.write_text("not a folder")
    with pytest.warns(RuntimeWarning, match="cannot be written") as notices:
        sim = Simulator(arm2, ismc, settings, cache=bad)
    assert len(notices) == 1 and len(str(notices[0].message).splitlines()) == 1
    np.testing.assert_array_equal(sim.simulate(case.x0, reference_input(case)).x, good.x)


class _NaNAfter:
    """A law whose torque turns NaN once its reference (sin t, about t) passes 0.05."""

    name, n_states = "nan_after", 0

    def initial_state(self, x0, ref0):
        return ca.DM.zeros(0)

    def output(self, x, xi, ref):
        return ca.sqrt(0.05 - ref.q)

    def integrand(self, x, xi, ref, u):
        return ca.DM.zeros(0)


def test_a_state_that_turns_nan_ends_the_run_at_once(tmp_path):
    """NaN is caught at the first sample it reaches (fmax alone would drop it)."""
    sim = Simulator(_double_integrator(1.0), _NaNAfter(), SimulationSettings(dt=1e-3, duration=0.2),
                    cache=tmp_path)
    traj = sim.simulate([0.0, 0.0], [0.0, 1.0, 1.0, 0.0])
    first_nan = np.flatnonzero(~np.isfinite(traj.x).all(axis=1))
    assert not traj.status.completed and first_nan.size == 1  # the run stops at that sample
    assert traj.status.diverged_at == pytest.approx(traj.t[first_nan[0]]) and traj.t[-1] < 0.06
    start_bad = Simulator(_double_integrator(1.0), _Zero(), SimulationSettings(dt=1e-3, duration=0.1),
                          cache=tmp_path).simulate([0.0, np.nan], [0, 0, 1, 0])
    assert start_bad.status.diverged_at == 0.0 and len(start_bad.t) == 2


def test_settings_take_numpy_numbers_and_keep_the_grid():
    settings = SimulationSettings(dt=np.float64(1e-4), duration=np.int64(10))
    assert settings.steps == 100_000
    assert SimulationSettings(dt=1e-4, duration=80.0).steps == 800_000


def test_the_cache_key_covers_what_shapes_or_runs_the_library(monkeypatch):
    """The engine's sources, the compiler's version, the libraries and, for native code, the
    CPU's instruction set are in every key (a cache shared between machines or upgrades must
    not load a library built for another)."""
    from sim.engine.backends import cache

    base = cache.cache_key(["step"], "/usr/bin/gcc")
    assert cache.cache_key(["step"], "/usr/bin/gcc", libs=("-lmvec", "-lm")) != base
    native = ("-O3", "-march=native")
    here = cache.cache_key(["step"], "/usr/bin/gcc", native)
    monkeypatch.setattr(cache, "cpu_identity", lambda: "sse2")
    assert cache.cache_key(["step"], "/usr/bin/gcc", native) != here
    assert cache.cache_key(["step"], "/usr/bin/gcc") == base  # portable code ignores the CPU
    monkeypatch.setattr(cache, "compiler_identity", lambda compiler: "gcc (Debian 99) 99.0")
    assert cache.cache_key(["step"], "/usr/bin/gcc") != base
    monkeypatch.setattr(cache, "engine_hash", lambda: "another engine")
    assert cache.cache_key(["step"], "/usr/bin/gcc") != base


def test_a_run_names_its_signals(arm2):
    """``traj["q1"]`` and ``traj.signal_names``, as python-control's time responses."""
    from sim.core.scenarios import paper_cases as cases

    ctl = design_ismc(ISMCSettings(), arm2, operating_point_model(arm2))
    case = cases()["I"]
    traj = Simulator(arm2, ctl, SimulationSettings(dt=1e-3, duration=0.05), mode="vm").simulate(
        case.x0, case)
    commanded = () if traj.u_cmd is None else ("u_cmd1", "u_cmd2")
    assert traj.signal_names == ("t", "q1", "q2", "dq1", "dq2", "u1", "u2", "xi1", "xi2", "xi3",
                                 "xi4", *commanded)
    np.testing.assert_array_equal(traj["q2"], traj.q[:, 1])
    np.testing.assert_array_equal(traj["dq1"], traj.dq[:, 0])
    np.testing.assert_array_equal(traj["u2"], traj.u[:, 1])
    np.testing.assert_array_equal(traj["t"], traj.t)
    for bad in ("q3", "q0", "x1", "q", 1):
        with pytest.raises(KeyError, match="no signal"):
            traj[bad]

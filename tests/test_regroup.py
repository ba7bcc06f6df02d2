"""The compiled loop's hoisted invariant part and the regrouped loop (issue 26, item 2).

The loop as derived (``regroup=False``) computes what it computed before, bit for bit: the
driver only runs the part of the step that is the same at every step once per call.
Regrouping changes the plant's arithmetic (:mod:`sim.engine.collect`), so it agrees with the
loop as derived to rounding (the tolerance ``bench.lean_c`` states), while its compiled code,
its virtual-machine run and its exact SIMD lanes still equal each other bit for bit. The
simulator regroups by default where it pays (the planar arms here; URDF chains in
``tests/urdf/test_regroup_default.py``).
"""
import casadi as ca
import numpy as np
import pytest

from bench.lean_c import REGROUPED_TOLERANCE, measures_agreement
from sim.core.scenarios import paper_cases
from sim.engine.backends.codegen import (
    function_source,
    hoisted_source,
    passthrough_entries,
    varying_operations,
)
from sim.engine.collect import REGROUP_GROWTH, collected, regroup_pays
from sim.engine.graph import default_regroup
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.runs import design_controller
from tests.conftest import SEEDS, random_state

LAWS = ("ismc", "lqrt", "oismc")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("regroup-cache")


@pytest.fixture(scope="module")
def controllers(arm2):
    return {name: design_controller(name, arm2) for name in LAWS}


def test_the_invariant_part_leaves_the_step(arm2, controllers):
    """The parameters' products, and what the step characteristics keep from sample 0, are
    computed in ``_invariant``; the step reads none of the parameters and runs fewer
    statements than the whole step."""
    sim = Simulator(arm2, controllers["ismc"], SimulationSettings(dt=1e-4, duration=0.01),
                    mode="vm")
    step = sim.step
    z, p = step.index_in("z"), step.index_in("p")
    entries = sorted(passthrough_entries(step, z, step.index_out("z_next")))
    case = paper_cases()["I"]
    inputs = sim.prepare(case.x0, reference_input(case))
    z0 = sim.initial_state(inputs)
    z0[1:5] += np.random.default_rng(0).uniform(-0.1, 0.1, 4)
    args = {name: z0 if name == "z" else inputs[name] for name in step.name_in()}
    z1 = np.asarray(step.call(args)["z_next"]).ravel()
    moved = np.flatnonzero(z1 != z0)
    assert entries and not set(entries) & set(moved)   # what it names stays as it was
    constant = [i for i, name in enumerate(step.name_in()) if name != "z"]
    source, size = hoisted_source(step, "s", constant, [(z, e) for e in entries])
    invariant, body = source.split("static inline void s(", 1)
    assert size > 20 and f"arg[{p}]" in invariant and f"arg[{p}]" not in body
    statements = [line for line in body.splitlines() if line.startswith("  w")]
    whole = [line for line in function_source(step, "s").splitlines() if line.startswith("  w")]
    assert len(statements) < len(whole) - size


def test_the_derived_compiled_loop_equals_the_virtual_machine_bit_for_bit(arm2, controllers,
                                                                          cache):
    settings = SimulationSettings(dt=1e-4, duration=0.2)
    case = paper_cases()["III"]
    for name in ("ismc", "oismc"):
        runs = [Simulator(arm2, controllers[name], settings, cache=cache, mode=mode,
                          regroup=False)
                .simulate(case.x0, reference_input(case)) for mode in ("auto", "vm")]
        assert runs[0].x.shape == (settings.steps + 1, 4)
        np.testing.assert_array_equal(runs[0].x, runs[1].x)
        np.testing.assert_array_equal(runs[0].u, runs[1].u)


@pytest.mark.parametrize("seed", SEEDS)
def test_the_collected_model_equals_the_model_to_rounding(model, seed):
    """``f`` regrouped against ``f``, at seeded random states, torques and parameters."""
    rng = np.random.default_rng(seed)
    f = model.functions["f"]
    g = collected(f, ("p",))
    for _ in range(20):
        q, dq, u = random_state(rng, model.n)
        p = model.p * rng.uniform(0.5, 1.5, model.p.size)
        x = np.concatenate([q, dq])
        want = np.asarray(f(x, u, p)).ravel()
        np.testing.assert_allclose(np.asarray(g(x, u, p)).ravel(), want, rtol=1e-12,
                                   atol=1e-12 * np.max(np.abs(want)))


def test_the_collected_solve_divides_once_per_acceleration(arm2):
    """The expanded solve divides by the determinant once per entry of M^-1 (three for two
    links); regrouped, each of the two accelerations is one quotient."""
    f = arm2.functions["f"]
    assert _divisions(f) == 3
    assert _divisions(collected(f, ("p",))) == 2


def test_the_planar_models_regroup_by_default(model):
    """Every committed (planar) model: regrouped, a step evaluates no more than
    :data:`REGROUP_GROWTH` times the operations (1.0-1.1 times, in fact), and fewer
    divisions, so the simulator and the export regroup it unless told not to."""
    f = model.functions["f"]
    g = collected(f, ("p",))
    derived, regrouped = (varying_operations(h, [f.index_in("p")]) for h in (f, g))
    assert derived <= regrouped <= REGROUP_GROWTH * derived
    assert _divisions(g) < _divisions(f)
    assert regroup_pays(f, ("p",)) and default_regroup(model)
    assert regroup_pays(f, ["p"])              # any sequence of names


def test_a_function_that_would_grow_is_not_regrouped(monkeypatch):
    """One sum of five terms, ``s = x0 + x1 + x2 + x3 + p x4``, scales six outputs
    ``s x5 .. s x10``: as written, 5 operations for ``s`` and 6 products (11); distributed
    over its atoms, every output repeats the sum (4 additions each, 24 in all, past 1.5 x 11).
    The verdict is no, reached before the last output is collected; asked for, the function
    is still regrouped, and equal to it to rounding."""
    import sim.engine.collect as collect

    x, p = ca.SX.sym("x", 11), ca.SX.sym("p", 1)
    total = x[0] + x[1] + x[2] + x[3] + p * x[4]
    f = ca.Function("f", [x, p], [ca.vertcat(*[total * x[i] for i in range(5, 11)])],
                    ["x", "p"], ["y"])
    assert varying_operations(f, [1]) == 11
    stopped = []
    real = collect._collect

    def spy(*args, **kwargs):
        try:
            return real(*args, **kwargs)
        except collect._OverBudget:
            stopped.append(kwargs.get("budget"))
            raise

    monkeypatch.setattr(collect, "_collect", spy)
    assert not regroup_pays(f, ("p",))
    assert stopped == [REGROUP_GROWTH * 11]
    g = collected(f, ("p",))
    assert varying_operations(g, [1]) > REGROUP_GROWTH * 11
    v, k = np.random.default_rng(3).normal(size=11), np.array([0.7])
    np.testing.assert_allclose(np.asarray(g(v, k)).ravel(), np.asarray(f(v, k)).ravel(),
                               rtol=1e-13)


def test_regrouping_needs_the_named_inputs(monkeypatch):
    """A function without an input of the parameters' name, or one the collector fails on,
    stays as derived (the latter with a warning): an optimisation does not stop a run."""
    import sim.engine.collect as collect

    x, q = ca.SX.sym("x", 2), ca.SX.sym("q", 1)
    f = ca.Function("f", [x, q], [q * ca.sin(x)], ["x", "q"], ["y"])
    assert not regroup_pays(f, ("p",))

    def broken(*args, **kwargs):
        raise KeyError("an operation the collector does not know")

    monkeypatch.setattr(collect, "_collect", broken)
    collect._verdict.cache_clear()
    with pytest.warns(RuntimeWarning, match="runs it as derived"):
        assert not regroup_pays(f, ("q",))
    collect._verdict.cache_clear()


def _divisions(fun) -> int:
    return sum(fun.instruction_id(k) in (ca.OP_DIV, ca.OP_INV)
               for k in range(fun.n_instructions()))


def test_only_an_sx_function_is_regrouped():
    """A function the collector cannot read (an MX graph) is left as it is."""
    x = ca.MX.sym("x", 2)
    p = ca.MX.sym("p", 1)
    mx = ca.Function("f", [x, p], [p * ca.sin(x)], ["x", "p"], ["y"])
    assert not regroup_pays(mx, ("p",))
    with pytest.raises(TypeError, match="not an SX function"):
        collected(mx, ("p",))


@pytest.mark.parametrize("name", LAWS)
def test_the_regrouped_loop_agrees_with_the_loop_as_derived(arm2, controllers, cache, name):
    """Every case of the paper, 0.5 s: the trajectory to 1e-13 rad and every measure within
    the stated tolerance (1e-12 relative; steady-state errors 1e-15 rad)."""
    settings = SimulationSettings(dt=1e-4, duration=0.5)
    derived = Simulator(arm2, controllers[name], settings, cache=cache, regroup=False)
    regrouped = Simulator(arm2, controllers[name], settings, cache=cache)
    assert regrouped.options.regroup and not derived.options.regroup
    for case in paper_cases().values():
        a = derived.simulate(case.x0, reference_input(case))
        b = regrouped.simulate(case.x0, reference_input(case))
        assert np.ptp(a.x[:, 0]) + np.ptp(a.x[:, 1]) > 1e-2   # the arm moved
        np.testing.assert_allclose(b.x, a.x, rtol=0, atol=1e-13)
        got = measures_agreement(a.metrics, b.metrics)
        assert got["within_tolerance"], (name, case.name, got, REGROUPED_TOLERANCE)


def test_the_regrouped_loop_is_bit_for_bit_across_backends(arm2, controllers, cache):
    """Regrouped, the compiled loop, the virtual machine and the exact SIMD lanes compute the
    same bits (the contract holds for whatever the engine computes)."""
    settings = SimulationSettings(dt=1e-4, duration=0.1)
    case = paper_cases()["II"]
    sim = Simulator(arm2, controllers["ismc"], settings, cache=cache)
    vm = Simulator(arm2, controllers["ismc"], settings, mode="vm")
    assert sim.options.regroup and vm.options.regroup
    a = sim.simulate(case.x0, reference_input(case))
    b = vm.simulate(case.x0, reference_input(case))
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.u, b.u)
    lanes = sim.lanes("exact")
    if lanes is None:
        pytest.skip("no SIMD lanes on this machine")
    inputs = sim.prepare(case.x0, reference_input(case))
    state = lanes.start([sim.initial_state(inputs)], [inputs])
    lanes.advance(state, settings.steps, None)
    z = lanes.lane(state, 0)
    np.testing.assert_array_equal(z[sim.layout.sample.slice("x")], a.x[-1])


def test_the_native_build_computes_the_portable_builds_bits(arm2, controllers, tmp_path,
                                                            monkeypatch):
    """The scalar loop is built for this CPU (``-march=native``, no fused multiply-add) and
    computes the same bits as the portable build, which it falls back to, without a warning,
    when the native build fails."""
    import warnings

    import sim.engine.simulator as simulator
    from sim.engine.backends.cache import COMPILE_FLAGS, NATIVE_COMPILE_FLAGS

    settings = SimulationSettings(dt=1e-4, duration=0.2)
    case = paper_cases()["II"]
    native = Simulator(arm2, controllers["oismc"], settings, cache=tmp_path / "native")
    built = []
    real = simulator.load_or_build

    def portable_only(*args, flags=COMPILE_FLAGS, **kwargs):
        built.append(tuple(flags))
        if flags == NATIVE_COMPILE_FLAGS:
            raise RuntimeError("cc: error: unrecognized command-line option '-march=native'")
        return real(*args, flags=flags, **kwargs)

    monkeypatch.setattr(simulator, "load_or_build", portable_only)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        portable = Simulator(arm2, controllers["oismc"], settings, cache=tmp_path / "portable")
    assert built == [NATIVE_COMPILE_FLAGS, COMPILE_FLAGS] and portable.backend == "compiled"
    a = native.simulate(case.x0, reference_input(case))
    b = portable.simulate(case.x0, reference_input(case))
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.u, b.u)
    np.testing.assert_array_equal(a.metrics.mse, b.metrics.mse)

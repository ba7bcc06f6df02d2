"""SIMD lanes against the scalar engine: exact lanes bit for bit, fast lanes to rounding, and
lanes that never disturb one another (a diverging lane, padding lanes)."""
import math

import numpy as np
import pytest

from sim.controllers import names
from sim.core.scenarios import paper_cases
from sim.engine.batch import lockstep, run_batch
from sim.engine.hardware import HardwareProfile
from sim.engine.layout import reference_input
from sim.engine.online_metrics import finalize
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.perturbations import (
    PerturbationSettings,
    draw_samples,
    noise_record,
)
from sim.studies.common.runs import design_controller

SETTINGS = SimulationSettings(dt=1e-3, duration=0.3)
#: A sampled-data profile touching every hardware input: limit, friction, period, delay,
#: encoder, rate filter.
SAMPLED = HardwareProfile(torque_limit=(15.0, 8.0), viscous=0.05, coulomb=0.1, period=2e-3,
                          delay=1, encoder_counts=4096, rate_filter_hz=100.0, source="test")
#: Fast lanes (libmvec sin/cos, documented to 4 ulp) after one step from the same state.
ONE_STEP_RTOL = 1e-12
#: Fast against exact lanes over SETTINGS' 300 steps, relative, on every measure (8e-15 measured;
#: a sign law amplifies the rounding of each step over longer runs: `make bench` reports 10 s).
SHORT_RUN_RTOL = 1e-12


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("lanes-cache")


def _simulator(arm2, name, cache, hardware=None):
    return Simulator(arm2, design_controller(name, arm2), SETTINGS, cache=cache, exogenous=True,
                     disturbance=True, hardware=hardware)


def _runs(sim, arm2, count: int, seed: int = 0):
    """``count`` different runs: the paper's cases in turn, perturbed plants and torque
    disturbances, each with its own noise record."""
    cases = list(paper_cases(arm2.n).values())
    samples = draw_samples(arm2, PerturbationSettings(), count, seed)
    runs, rows = [], []
    for k, s in enumerate(samples):
        case = cases[k % len(cases)]
        runs.append(sim.prepare(case.x0, reference_input(case), p=s.p, d=s.d))
        rows.append(noise_record(PerturbationSettings(), s.noise_seed, SETTINGS.steps, arm2.n,
                                 SETTINGS.dt))
    return runs, rows


def _lanes(backend, sim, runs, rows, steps=None):
    """The carried state of every run after ``steps`` (default: all) steps in one lane group."""
    state = backend.start([sim.initial_state(r) for r in runs], runs)
    backend.advance(state, SETTINGS.steps if steps is None else steps, rows)
    return [backend.lane(state, l).copy() for l in range(len(runs))]


def _metrics(sim, z, inputs):
    acc = z[sim.layout.sample.slice("acc")]
    return finalize(acc, sim.model.n, int(z[0]), SETTINGS.dt, inputs["r"],
                    SETTINGS.divergence_bound)


def _measure_vector(m) -> np.ndarray:
    values = [math.nan if m.status.diverged_at is None else m.status.diverged_at]
    if m.completed:
        values += [*m.mse, *m.eci, *m.max_error]
        values += [v for key in sorted(m.chattering) for v in m.chattering[key]]
        values += [v for link in sorted(m.step) for v in m.step[link].as_dict().values()]
    return np.array(values, dtype=float)


@pytest.mark.parametrize("hardware", [None, SAMPLED], ids=["continuous", "sampled"])
@pytest.mark.parametrize("name", names())
def test_exact_lanes_equal_the_scalar_engine_bit_for_bit(arm2, cache, name, hardware):
    """Every law (sign(s) included), every run its own plant, disturbance and noise."""
    sim = _simulator(arm2, name, cache, hardware)
    backend = sim.lanes("exact")
    runs, rows = _runs(sim, arm2, backend.width)
    lanes = _lanes(backend, sim, runs, rows)
    x_block, xi_block = sim.layout.sample.slice("x"), sim.layout.sample.slice("xi")
    for z, inputs, w in zip(lanes, runs, rows):
        scalar = sim.run(inputs, w)
        np.testing.assert_array_equal(z[x_block], scalar.x[-1])
        np.testing.assert_array_equal(z[xi_block], scalar.xi[-1])
        np.testing.assert_array_equal(_measure_vector(_metrics(sim, z, inputs)),
                                      _measure_vector(scalar.metrics))


@pytest.mark.parametrize("name", names())
def test_fast_lanes_agree_to_rounding_in_one_step_from_random_states(arm2, cache, name):
    """From seeded random carried states (angles, rates and the law's own states), one step
    of the fast lanes against the exact ones (which equal the scalar engine)."""
    sim = _simulator(arm2, name, cache)
    fast, exact = sim.lanes("fast"), sim.lanes("exact")
    runs, rows = _runs(sim, arm2, fast.width, seed=1)
    rng = np.random.default_rng(7)
    layout = sim.layout.sample
    starts = []
    for inputs in runs:
        z = sim.initial_state(inputs)
        z[layout.slice("x")] = np.r_[rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2)]
        z[layout.slice("xi")] = rng.uniform(-1, 1, layout.sizes[layout.names.index("xi")])
        starts.append(z)
    out = {}
    for label, backend in (("fast", fast), ("exact", exact)):
        state = backend.start(starts, runs)
        backend.advance(state, 1, [w[:1] for w in rows])
        out[label] = np.array([backend.lane(state, l) for l in range(len(runs))])
    moved = layout.slice("x").start, layout.slice("u_last").stop   # x, xi, u_last
    a, b = (out[k][:, moved[0]: moved[1]] for k in ("fast", "exact"))
    np.testing.assert_allclose(a, b, rtol=ONE_STEP_RTOL, atol=ONE_STEP_RTOL)


@pytest.mark.parametrize("name", names())
def test_fast_lanes_agree_over_a_short_run(arm2, cache, name):
    sim = _simulator(arm2, name, cache)
    fast, exact = sim.lanes("fast"), sim.lanes("exact")
    runs, rows = _runs(sim, arm2, fast.width, seed=2)
    for a, b, inputs in zip(_lanes(fast, sim, runs, rows), _lanes(exact, sim, runs, rows), runs):
        np.testing.assert_allclose(_measure_vector(_metrics(sim, a, inputs)),
                                   _measure_vector(_metrics(sim, b, inputs)), rtol=SHORT_RUN_RTOL)


@pytest.mark.parametrize("math_mode", ["exact", "fast"])
def test_a_diverging_lane_leaves_the_others_bit_for_bit_unchanged(arm2, cache, math_mode):
    """Lane 1 starts with a NaN rate, lane 2 gets a 1e5 N m step at 0.1 s; every other lane
    equals its run alone (in the scalar engine for exact lanes, alone in a lane group for
    fast ones), and the diverging lanes report the scalar engine's times."""
    sim = _simulator(arm2, "ismc", cache)
    backend = sim.lanes(math_mode)
    if backend.width < 3:
        pytest.skip("needs three lanes")
    runs, rows = _runs(sim, arm2, backend.width, seed=3)
    case = paper_cases()["I"]
    runs[1] = sim.prepare(np.r_[case.x0[:3], np.nan], reference_input(case))
    d = np.zeros(8)
    d[[0, 1]] = [1e5, 0.1]
    runs[2] = sim.prepare(case.x0, reference_input(case), d=d)
    together = _lanes(backend, sim, runs, rows)
    for l, (z, inputs, w) in enumerate(zip(together, runs, rows)):
        alone = sim.run(inputs, w)
        metrics = _metrics(sim, z, inputs)
        if l in (1, 2):
            assert not metrics.completed
            assert metrics.status.diverged_at == alone.status.diverged_at
            assert (metrics.status.diverged_at == 0.0) == (l == 1)
            continue
        assert metrics.completed
        expected = _lanes(backend, sim, [inputs], [w])[0] if math_mode == "fast" else None
        if expected is None:
            np.testing.assert_array_equal(z[sim.layout.sample.slice("x")], alone.x[-1])
            np.testing.assert_array_equal(_measure_vector(metrics), _measure_vector(alone.metrics))
        else:
            np.testing.assert_array_equal(z, expected)


@pytest.mark.parametrize("math_mode", ["exact", "fast"])
def test_padding_lanes_change_nothing(arm2, cache, math_mode):
    """Runs in a group of fewer than W (padded by repeating the last run) equal the same runs
    in a full group, bit for bit."""
    sim = _simulator(arm2, "oismc", cache)
    backend = sim.lanes(math_mode)
    runs, rows = _runs(sim, arm2, backend.width, seed=4)
    full = _lanes(backend, sim, runs, rows)
    for count in sorted({1, max(1, backend.width // 2), backend.width - 1}):
        part = _lanes(backend, sim, runs[:count], rows[:count])
        for a, b in zip(part, full[:count]):
            np.testing.assert_array_equal(a, b)


def test_batches_do_not_depend_on_threads_or_grouping(arm2, cache):
    """run_batch: the same metrics with 1 or 2 threads, and for a run whatever else is in
    its lane group."""
    sim = Simulator(arm2, design_controller("lqrt", arm2), SETTINGS, cache=cache,
                    disturbance=True)
    cases = list(paper_cases().values())
    runs = [sim.prepare(c.x0, reference_input(c), p=s.p, d=s.d)
            for c in cases for s in draw_samples(arm2, PerturbationSettings(), 7, 5)]
    one, two = run_batch(sim, runs, threads=1), run_batch(sim, runs, threads=2)
    shifted = run_batch(sim, runs[3:], threads=2)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(_measure_vector(a), _measure_vector(b))
    for a, b in zip(one[3:], shifted):
        np.testing.assert_array_equal(_measure_vector(a), _measure_vector(b))


def test_lockstep_shares_one_noise_chunk_between_groups(arm2, cache):
    """The robustness study's pairing: lane l of every group gets the same noise rows."""
    sims = [_simulator(arm2, name, cache) for name in ("ismc", "lqrt")]
    backends = [s.lanes("exact") for s in sims]
    width = min(b.width for b in backends)
    streams = None
    groups = []
    for sim, backend in zip(sims, backends):
        runs, streams = _runs(sim, arm2, width, seed=6)
        groups.append((sim, backend, runs))
    metrics = lockstep(groups, lambda start, count: [w[start: start + count] for w in streams])
    for (sim, _, runs), ms in zip(groups, metrics):
        for inputs, w, m in zip(runs, streams, ms):
            np.testing.assert_array_equal(_measure_vector(m),
                                          _measure_vector(sim.run(inputs, w).metrics))

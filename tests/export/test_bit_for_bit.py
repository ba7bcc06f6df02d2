"""The exported C reproduces the engine's sampled-data run bit for bit, for every law."""
from __future__ import annotations

import numpy as np
import pytest

from sim.controllers import names
from sim.engine.hardware import HardwareProfile
from sim.export.check import compare, engine_run
from sim.export.write import write_export


@pytest.mark.parametrize("law", names())
def test_every_law_on_arm2_lab_profile_is_bit_for_bit(law, exported, harness_run):
    export = exported(law)
    x, tau = harness_run(export)
    run = engine_run(export)
    assert run.status.completed
    result = compare(x, tau, run.x, run.u)
    assert result.steps == export.spec.settings.steps
    assert result.bitwise, result.summary()
    # the law acted: torques reached the limit or at least moved the arm off its start
    assert np.abs(run.u).max() > 1.0
    # one period of delay: nothing is applied over the first period (10 steps)
    assert not tau[:10].any() and tau[10:].any()


@pytest.mark.parametrize("profile", [
    HardwareProfile(period=5e-4, delay=2, encoder_counts=4096, torque_limit=(30.0, 12.0),
                    source="delay 2, measured rates"),
    HardwareProfile(period=1e-3, encoder_counts=65536, rate_filter_hz=100.0, torque_limit=25.0,
                    max_velocity=4.0, source="no delay, torque-speed curve"),
])
def test_other_sampled_profiles_are_bit_for_bit(profile, lab_spec, tmp_path, harness_run):
    """Delays other than one, rates as measured (no rate filter), a torque-speed curve."""
    export = write_export(lab_spec("lqrt", profile=profile), tmp_path)
    x, tau = harness_run(export)
    result = compare(x, tau, engine_run(export).x, engine_run(export).u)
    assert result.bitwise, result.summary()


@pytest.mark.parametrize("case", ["II", "III"])
@pytest.mark.parametrize("law", ["oismc", "super_twisting"])
def test_sine_references_are_bit_for_bit(law, case, lab_spec, tmp_path, harness_run):
    """The reference C at every control instant is the engine's, so sines change nothing."""
    from sim.core.scenarios import cases_for

    spec = lab_spec(law)
    export = write_export(lab_spec(law, scenario=cases_for(spec.model)[case]), tmp_path)
    x, tau = harness_run(export)
    run = engine_run(export)
    result = compare(x, tau, run.x, run.u)
    assert result.bitwise, result.summary()


@pytest.mark.parametrize("law, file, case", [
    ("computed_torque", "arm2_points.toml", "pick"),     # minimum-jerk via points
    ("ismc", "arm2_points.toml", "sweep"),               # a quintic spline and a hold
    ("lqrt", "arm2_recorded.toml", None),                # a recording (cubic spline)
])
def test_via_points_and_recordings_are_bit_for_bit(law, file, case, lab_spec, tmp_path,
                                                   harness_run):
    """A streamed reference is tabulated at the control instants: the engine's own samples."""
    from pathlib import Path

    from sim.core.scenario_file import load_scenarios

    spec = lab_spec(law)
    root = Path(__file__).resolve().parents[2]
    cases = load_scenarios(root / "scenarios" / file, spec.model,
                           duration=spec.settings.duration).cases
    scenario = cases[case] if case else next(iter(cases.values()))
    assert scenario.streamed
    export = write_export(lab_spec(law, scenario=scenario), tmp_path)
    assert export.functions.table.shape == (spec.settings.steps // 10 + 1, 6)
    x, tau = harness_run(export)
    run = engine_run(export)
    result = compare(x, tau, run.x, run.u)
    assert result.bitwise, result.summary()

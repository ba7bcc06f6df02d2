"""A law exported from a URDF arm (UR5 and Panda, derived from example-robot-data) is the
engine's, bit for bit, under the lab profile for any arm (the drives' own effort limits)."""
from __future__ import annotations

import pytest

from armctl.base.interrupts import run_child
from sim.core.model import load_model
from sim.core.scenarios import cases_for
from sim.engine.hardware import load_profile
from sim.engine.settings import SimulationSettings
from sim.export.check import build_harness, compare, engine_run, read_harness_csv
from sim.export.spec import ExportSpec
from sim.export.write import write_export


@pytest.mark.slow
@pytest.mark.parametrize("arm, law", [("ur5", "ismc"), ("ur5", "computed_torque"),
                                       ("panda", "lqrt")])
def test_urdf_arm_export_is_bit_for_bit(arm, law, urdf_models, tmp_path):
    model = load_model(urdf_models / arm)
    spec = ExportSpec(model=model, controller=law, profile=load_profile("lab_any_arm"),
                      settings=SimulationSettings(dt=1e-4, duration=0.05),
                      scenario=cases_for(model)["II"], prefix=f"{arm}_{law}")
    export = write_export(spec, tmp_path)
    build_harness(tmp_path)
    done = run_child([str(tmp_path / "harness"), str(tmp_path / "harness.csv")])
    assert done.returncode == 0, done.stderr
    x, tau = read_harness_csv(tmp_path / "harness.csv", model.n)
    run = engine_run(export)
    result = compare(x, tau, run.x, run.u)
    assert result.bitwise, result.summary()
    assert tau[10:].any()  # the torque arrived after the one period of delay

"""Exports of the laws on arm2 under the lab profile, written once per session.

``exported(law, single=False)`` writes the export of ``law`` (case I, 0.3 s at dt = 1e-4,
``lab_2dof``: 1 kHz, one period of delay, a 14-bit encoder, a 200 Hz rate filter, a 25 N m
limit and joint friction) into a session folder and returns the
:class:`sim.export.write.Export`; ``harness_run(export)`` builds and runs its harness once and
returns ``(x, tau)``.
"""
from __future__ import annotations

import pytest

from armctl.base.interrupts import run_child
from sim.core.model import load_model
from sim.core.scenarios import cases_for
from sim.engine.hardware import load_profile
from sim.engine.settings import SimulationSettings
from sim.export.check import build_harness, read_harness_csv
from sim.export.spec import ExportSpec
from sim.export.write import write_export

#: The horizon of the session's exports: 300 control periods.
SETTINGS = SimulationSettings(dt=1e-4, duration=0.3)


def needs_tools(*tools: str) -> None:
    """Skip unless every tool is on the PATH; under CI (``CI=true``) fail instead."""
    import os

    from sim.export.targets import missing_tools

    missing = missing_tools(*tools)
    if missing:
        message = f"{', '.join(missing)} not installed (.ci/run installs them)"
        if os.environ.get("CI") == "true":
            pytest.fail(message)
        pytest.skip(message)


@pytest.fixture(scope="session")
def lab_spec():
    """``spec(law, single=False, **changes)``: the ExportSpec of ``law`` on arm2, case I."""
    model, profile = load_model("arm2"), load_profile("lab_2dof")

    def spec(law: str, single: bool = False, **changes) -> ExportSpec:
        fields = dict(model=model, controller=law, profile=profile, settings=SETTINGS,
                      scenario=cases_for(model)["I"], prefix=law, single=single)
        return ExportSpec(**{**fields, **changes})
    return spec


@pytest.fixture(scope="session")
def exported(tmp_path_factory, lab_spec):
    """``exported(law, single=False)``: the law's export on arm2 (written once)."""
    done = {}

    def export(law: str, single: bool = False):
        if (law, single) not in done:
            folder = tmp_path_factory.mktemp(f"{law}_{'f32' if single else 'f64'}")
            done[law, single] = write_export(lab_spec(law, single), folder)
        return done[law, single]
    return export


@pytest.fixture(scope="session")
def harness_run():
    """``harness_run(export)``: build and run the export's harness once; ``(x, tau)``."""
    done = {}

    def run(export):
        folder = export.files[0].parent
        if folder not in done:
            build_harness(folder)
            finished = run_child([str(folder / "harness"), str(folder / "harness.csv")])
            assert finished.returncode == 0, finished.stderr
            done[folder] = read_harness_csv(folder / "harness.csv", export.functions.n)
        return done[folder]
    return run

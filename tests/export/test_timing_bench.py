"""``python -m bench.export_timing`` measures what it says (no timing is asserted)."""
from __future__ import annotations

from bench.export_timing import BUDGET_NS, measure
from sim.core.model import load_model
from sim.engine.hardware import load_profile


def test_the_timing_program_runs_the_step_and_the_plant(tmp_path):
    row = measure(load_model("arm2"), "lqrt", load_profile("lab_2dof"), False, tmp_path)
    assert row["step_ns"] > 0 and row["plant_ns"] > 0
    assert row["budget"] == row["step_ns"] / BUDGET_NS
    assert row["vs_plant"] == row["step_ns"] / row["plant_ns"]
    assert row["state_bytes"] == 88  # xi (4) + q_prev, v_filt, u_cmd (2 each) + line (2), int

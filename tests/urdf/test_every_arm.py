"""Issue 20's acceptance on the arms of example-robot-data: ``armctl compare --model M`` with its
defaults runs every law of the registry to completion, each stepped joint settles within the
scenario's horizon, and the default scenario stays inside the joint limits; the same under
the lab profile scaled to the arm (``profiles/lab_any_arm.toml``: the drives' own effort
limits, 1 kHz, one period of delay, a 14-bit encoder, a 200 Hz rate filter).

The arms: UR5 (6 joints), Panda (7), Panda with a finger (8, the last prismatic), Kinova
Gen2 (6, a light coupled wrist), xArm7 (7, heavy URDF friction on light joints), Unitree Z1
(6, likewise) and SO-101 (5, a hobby arm of a few hundred grams), each in the ideal loop, and
the lab profile on three of them (``LAB_ARMS``). Each derives in seconds; the compiled loops
take most of the time, hence ``slow``; ``make any-arm`` runs both loops on all of them and
UR3 and UR10 (docs/any-arm.md).
"""
import json

import numpy as np
import pytest

from bench.any_arm import ARMS
from bench.pinocchio_reference import ROBOTS
from derive.codegen.chain import write_urdf_model
from sim.controllers import names
from sim.core.model import load_model

ACCEPTANCE_ARMS = ["ur5", "panda", "panda_finger", "kinova", "xarm7", "z1", "so101"]
LOOPS = {"ideal": [], "lab": ["--hardware", "lab_any_arm"]}
#: the lab profile on the arms that failed it before their designs were mended (Panda's
#: finger, Kinova's coupled wrist, xArm7's friction); ``make any-arm`` runs it on all nine
LAB_ARMS = ["panda_finger", "kinova", "xarm7"]
RUNS = [(arm, "ideal") for arm in ACCEPTANCE_ARMS] + [(arm, "lab") for arm in LAB_ARMS]
#: (arm, loop) -> the laws known not to settle there, and why (measured; the test fails when
#: one of them starts to settle, so that this list only shrinks). Empty since super-twisting's
#: twisting is linear inside the layer its loop's timing holds: before, its sampled chattering
#: (growing as L T^2) left Kinova's light wrist within +-11 mrad under the lab profile, wider
#: than the 2 % band (4.6 mrad) of the 0.23 rad steps the velocity limits allow
KNOWN_UNSETTLED: dict = {}


@pytest.fixture(scope="module")
def arms(tmp_path_factory):
    root = tmp_path_factory.mktemp("acceptance_arms")

    def derived(name):
        folder = root / name
        if not folder.is_dir():
            urdf, tip = ARMS[name]
            write_urdf_model(ROBOTS / urdf, folder, tip=tip)
        return folder
    return derived


@pytest.mark.slow
@pytest.mark.parametrize("arm, loop", RUNS)
def test_every_law_settles_on_the_arm_with_the_defaults(arms, tmp_path, arm, loop):
    from sim.compare import main

    folder = arms(arm)
    out = tmp_path / "r"
    assert main(["--model", str(folder), "--no-plots", "--quiet", "--out", str(out),
                 *LOOPS[loop]]) == 0
    results = json.loads((out / "results.json").read_text())
    assert results["config"]["controllers"] == names()
    horizon = results["config"]["duration"]
    model = load_model(folder)
    lower, upper = np.array(model.limits.lower), np.array(model.limits.upper)
    unsettled, laws = [], set()
    for run in results["runs"]:
        where = f"{run['controller']} case {run['case']}"
        assert run["error"] is None, where
        steps = run["step"] or {}
        assert steps, f"{where}: no joint steps"
        late = [joint for joint, step in steps.items()
                if step["settling_time"] is None or step["settling_time"] >= horizon]
        unsettled += [f"{where} {joint}" for joint in late]
        laws |= {run["controller"]} if late else set()
        with np.load(out / run["trajectory"]) as data:
            q_ref = data["q_ref"]
        assert np.all((q_ref >= lower - 1e-12) & (q_ref <= upper + 1e-12)), where
    assert laws == KNOWN_UNSETTLED.get((arm, loop), set()), unsettled


@pytest.mark.parametrize("arm", ACCEPTANCE_ARMS)
def test_the_default_steps_are_ones_the_designs_follow_within_the_velocity_limits(arms, arm):
    """A critically damped response at the designs' bandwidth w to a step h peaks at the rate
    h w / e: the default steps keep that within each joint's velocity limit (Kinova's 0.63
    rad/s joints step by 0.171 rad), inside the joint's range, and start at the design pose."""
    import math

    from sim.core.scenarios import BANDWIDTH, arm_cases, design_pose

    model = load_model(arms(arm))
    velocity = np.array(model.limits.velocity)
    lower, upper = np.array(model.limits.lower), np.array(model.limits.upper)
    q0 = design_pose(model)
    t = np.linspace(0, 5, 50001)
    for case in arm_cases(model).values():
        for i in case.step_links:
            h = case.references[i].offset - q0[i]
            assert 0 < h <= math.e * velocity[i] / BANDWIDTH + 1e-12, (case.name, i)
            rate = h * BANDWIDTH ** 2 * t * np.exp(-BANDWIDTH * t)  # d/dt of h (1 - (1 + wt) e^-wt)
            assert rate.max() <= velocity[i] * (1 + 1e-9)
            assert lower[i] <= q0[i] + h <= upper[i]

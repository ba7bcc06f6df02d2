"""MuJoCo, an independent simulator, agrees with armctl on UR5 (issue 23 item 3): loaded from
the same URDF (bench.mujoco_arm: inertias from the URDF, no contacts, RK4 at the same dt),
driven by the torques of an armctl ISMC run, it makes the same motion to 1e-8 rad over
0.2 s; a model 0.1 % off in gravity does not (the check can fail)."""
import numpy as np
import pytest

from bench.mujoco_arm import mujoco_model, replay
from sim.core.scenarios import paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.runs import design_controller
from tests.urdf.conftest import REAL_ARMS, ROBOTS, frictionless

pytest.importorskip("mujoco")

DT = 1e-4


@pytest.fixture(scope="module")
def ur5_run(urdf_models, tmp_path_factory):
    from sim.core.model import load_model

    model = frictionless(load_model(urdf_models / "ur5"))
    sim = Simulator(model, design_controller("ismc", model),
                    SimulationSettings(dt=DT, duration=0.2), cache=tmp_path_factory.mktemp("cache"))
    case = paper_cases(model.n)["I"]
    return model, case.x0, sim.simulate(case.x0, reference_input(case))


def _mujoco(model, gravity):
    return mujoco_model(ROBOTS / REAL_ARMS["ur5"][0], model.manifest["source"]["locked_joints"],
                        model.joint_names, DT, gravity)


def test_mujoco_makes_armctls_motion_from_armctls_torques(ur5_run):
    model, x0, traj = ur5_run
    g = dict(zip(model.parameter_names, model.p))["g"]
    q = replay(_mujoco(model, g), model.joint_names, x0, traj.u)
    assert q.shape == traj.x[:, :model.n].shape
    assert np.ptp(traj.x[:, :model.n], axis=0).min() > 0.1      # every joint moved
    assert np.abs(q - traj.x[:, :model.n]).max() <= 1e-8


def test_a_slightly_wrong_mujoco_model_disagrees(ur5_run):
    model, x0, traj = ur5_run
    g = dict(zip(model.parameter_names, model.p))["g"]
    q = replay(_mujoco(model, 1.001 * g), model.joint_names, x0, traj.u)
    assert np.abs(q - traj.x[:, :model.n]).max() > 1e-6

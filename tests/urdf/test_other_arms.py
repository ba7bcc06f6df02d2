"""Arms nothing was written for: every serial arm of example-robot-data we tried, including
sub-chains of trees (one arm of Baxter and of Talos, every other joint locked), continuous
joints (stored by Pinocchio as cos, sin), a point-mass link and a prismatic joint, against
Pinocchio."""
import numpy as np
import pytest

from bench.pinocchio_reference import ROBOTS, accuracy
from derive.codegen.chain import write_urdf_model
from sim.core.model import load_model

#: name -> (URDF below ROBOTS, --base, --tip, joints)
OTHERS = {
    "z1": ("z1_description/urdf/z1.urdf", None, None, 7),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None, None, 7),
    "so100": ("so_arm_description/urdf/so100.urdf", None, None, 6),
    "double_pendulum": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf",
                        None, None, 2),
    "twodofs": ("asr_twodof_description/urdf/TwoDofs.urdf", None, None, 2),
    "kinova": ("kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector", 6),
    "baxter_left": ("baxter_description/urdf/baxter.urdf", "torso", "left_gripper", 7),
    "talos_left": ("talos_data/robots/talos_reduced.urdf", "torso_2_link", "arm_left_7_link", 7),
    # a prismatic torso and 7 arm joints; the base carries antenna links whose inertia is
    # not positive definite, which is allowed: they never move with the chain
    "tiago": ("tiago_description/robots/tiago_no_hand.urdf", None, "arm_tool_link", 8),
    # a tool frame on a fixed joint beside the jaw's joint: a leaf, not a branch (#24)
    "so101": ("so_arm_description/urdf/so101.urdf", None, None, 6),
    # a slender link whose inertia has a zero principal moment: semidefinite, physical (#24)
    "finger_edu": ("finger_edu_description/robots/finger_edu.urdf", None, None, 3),
}


@pytest.mark.parametrize("name", sorted(OTHERS))
def test_other_arm_equals_pinocchio(name, tmp_path):
    path, base, tip, joints = OTHERS[name]
    write_urdf_model(ROBOTS / path, tmp_path / name, base=base, tip=tip)
    model = load_model(tmp_path / name)
    assert model.n == joints
    errors = accuracy(model, ROBOTS / path, states=100, seed=1)
    assert max(errors[k] for k in "MVGf") <= 1e-9, errors
    assert max(errors[k] for k in "AB") <= 1e-8, errors
    assert np.linalg.eigvalsh(model.M(np.zeros(joints))).min() > 0

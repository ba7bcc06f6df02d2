"""Real robots' URDFs (example-robot-data) derived once per test session, and Pinocchio.

UR5 and Panda are not committed under generated/: their URDFs live in a test-only
package, and a committed copy would be re-derived by a freshness test anyway. Each
session derives them into a temporary folder (a few seconds each).
"""
from __future__ import annotations

from importlib.metadata import distribution
from pathlib import Path

import numpy as np
import pytest

from derive.planar_urdf import planar_urdf
from derive.serial_codegen import write_urdf_model
from sim.model import load_model

ROBOTS = Path(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots"))
MODELS = Path(__file__).resolve().parents[2] / "models"
#: name -> (URDF below ROBOTS, --tip)
#: ``panda_finger`` ends at the left finger: 7 revolute joints and one prismatic, the
#: right finger (a mimic joint, off the chain) locked.
REAL_ARMS = {"ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
             "panda": ("panda_description/urdf/panda.urdf", "panda_link8"),
             "panda_finger": ("panda_description/urdf/panda.urdf", "panda_leftfinger")}


@pytest.fixture(scope="session")
def urdf_models(tmp_path_factory) -> Path:
    """Folder holding ur5/, panda/, panda_finger/, paper_arm2/ and planar3/ (derived)."""
    root = tmp_path_factory.mktemp("urdf_models")
    for name, (path, tip) in REAL_ARMS.items():
        write_urdf_model(ROBOTS / path, root / name, tip=tip)
    write_urdf_model(MODELS / "paper_arm2.urdf", root / "paper_arm2")
    (root / "planar3.urdf").write_text(planar_urdf(3))
    write_urdf_model(root / "planar3.urdf", root / "planar3")
    return root


@pytest.fixture(scope="session", params=sorted(REAL_ARMS))
def real_arm(request, urdf_models):
    """The real arms as loaded models, with their default (URDF) friction."""
    return load_model(urdf_models / request.param)


def frictionless(model):
    """``model`` with every viscous and Coulomb coefficient 0."""
    return model.with_parameters({name: 0.0 for name, kind in
                                  zip(model.parameter_names, model.parameter_kinds)
                                  if kind in ("viscous", "coulomb")})


def pinocchio_model(model):
    """Pinocchio's model of the same chain: built from the URDF, off-chain joints locked at 0."""
    import pinocchio as pin

    name = model.manifest["model"]
    full = pin.buildModelFromUrdf(str(ROBOTS / REAL_ARMS[name][0]))
    locked = [full.getJointId(j) for j in model.manifest["source"]["locked_joints"]]
    reduced = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
    assert [n for n in reduced.names][1:] == model.joint_names
    return reduced


def relative_error(ours, reference) -> float:
    """max |ours - reference| / max |reference| (the issue's measure)."""
    ours, reference = np.asarray(ours), np.asarray(reference)
    return float(np.abs(ours - reference).max() / np.abs(reference).max())

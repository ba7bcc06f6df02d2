"""Real robots' URDFs (example-robot-data) derived once per test session, and Pinocchio.

UR5 and Panda are not committed under generated/: their URDFs live in a test-only
package, and a committed copy would be re-derived by a freshness test anyway. Each
session derives them into a temporary folder (a few seconds each).
"""
from __future__ import annotations

from pathlib import Path

import pytest

from bench.pinocchio_reference import (
    REAL_ARMS,
    ROBOTS,
    frictionless,
    reduced_model,
    relative_error,
)
from derive.codegen.chain import write_urdf_model
from derive.planar.urdf import planar_urdf
from sim.core.model import load_model

MODELS = Path(__file__).resolve().parents[2] / "models"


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


def pinocchio_model(model):
    """Pinocchio's model of the same chain as ``model`` (one of :data:`REAL_ARMS`)."""
    ref = reduced_model(ROBOTS / REAL_ARMS[model.manifest["model"]][0],
                        model.manifest["source"]["locked_joints"])
    assert list(ref.names)[1:] == model.joint_names
    return ref


__all__ = ["MODELS", "REAL_ARMS", "ROBOTS", "frictionless", "pinocchio_model", "relative_error"]

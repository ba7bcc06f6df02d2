"""Pinocchio as the reference for URDF-derived models (tests and bench only).

The same chain as ``python -m derive --urdf``: Pinocchio's model built from the URDF,
with every joint the manifest lists as locked held at 0 (``buildReducedModel``).
Its terms: M = ``crba``, G = ``computeGeneralizedGravity``, V = ``nonLinearEffects``
- G, f = [dq; ``aba``], A and B from ``computeABADerivatives``; none of them has
friction. The error measure is the issue's: max abs error over max abs value.
"""
from __future__ import annotations

from importlib.metadata import distribution
from pathlib import Path

import numpy as np

__all__ = ["ROBOTS", "REAL_ARMS", "reduced_model", "configuration", "reference_terms",
           "relative_error", "accuracy", "frictionless"]

ROBOTS = Path(distribution("example-robot-data").locate_file(
    "cmeel.prefix/share/example-robot-data/robots"))
#: name -> (URDF below ROBOTS, --tip). ``panda_finger`` ends at the left finger: 7
#: revolute joints and one prismatic, the right finger (a mimic joint) locked.
REAL_ARMS = {"ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
             "panda": ("panda_description/urdf/panda.urdf", "panda_link8"),
             "panda_finger": ("panda_description/urdf/panda.urdf", "panda_leftfinger")}
TERMS = ("M", "V", "G", "f", "A", "B")


def reduced_model(urdf: Path, locked):
    """Pinocchio's model of ``urdf`` with the joints ``locked`` (names) held at 0."""
    import pinocchio as pin

    full = pin.buildModelFromUrdf(str(urdf))
    ids = [full.getJointId(j) for j in locked]
    return pin.buildReducedModel(full, ids, pin.neutral(full)) if ids else full


def _symmetric(upper: np.ndarray) -> np.ndarray:
    return np.triu(upper) + np.triu(upper, 1).T


def configuration(ref, q) -> np.ndarray:
    """Pinocchio's configuration vector for joint positions ``q``: a continuous joint's
    angle is stored as (cos q, sin q)."""
    parts = []
    for joint, angle in zip(list(ref.joints)[1:], q):
        parts.append([np.cos(angle), np.sin(angle)] if joint.nq == 2 else [angle])
    return np.concatenate(parts)


def reference_terms(ref, data, q, dq, u) -> dict:
    """Pinocchio's M, V, G, f, A, B at one state (module docstring)."""
    import pinocchio as pin

    n = ref.nv
    q = configuration(ref, q)
    M = _symmetric(pin.crba(ref, data, q))
    G = pin.computeGeneralizedGravity(ref, data, q).copy()
    V = pin.nonLinearEffects(ref, data, q, dq) - G
    ddq = pin.aba(ref, data, q, dq, u).copy()
    pin.computeABADerivatives(ref, data, q, dq, u)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [data.ddq_dq, data.ddq_dv]])
    B = np.vstack([np.zeros((n, n)), _symmetric(data.Minv)])
    return {"M": M, "V": V, "G": G, "f": np.concatenate([dq, ddq]), "A": A, "B": B}


def relative_error(ours, reference) -> float:
    """max |ours - reference| / max |reference| (the absolute error where the reference is
    identically 0, e.g. G of an arm moving in a horizontal plane)."""
    ours, reference = np.asarray(ours), np.asarray(reference)
    scale = np.abs(reference).max()
    return float(np.abs(ours - reference).max() / (scale if scale > 0 else 1.0))


def frictionless(model):
    """``model`` with every viscous and Coulomb coefficient 0."""
    return model.with_parameters({name: 0.0 for name, kind in
                                  zip(model.parameter_names, model.parameter_kinds)
                                  if kind in ("viscous", "coulomb")})


def accuracy(model, urdf: Path, states: int = 1000, seed: int = 10) -> dict:
    """Relative error of each term of ``model`` (friction set to 0) against Pinocchio over
    ``states`` seeded states: q in [-pi, pi], dq in [-3, 3], u in [-20, 20]."""
    model = frictionless(model)
    ref = reduced_model(urdf, model.manifest["source"]["locked_joints"])
    if [name for name in ref.names][1:] != model.joint_names:
        raise ValueError(f"Pinocchio's joints {list(ref.names)[1:]} are not {model.joint_names}")
    data = ref.createData()
    rng = np.random.default_rng(seed)
    n = model.n
    ours = {k: [] for k in TERMS}
    theirs = {k: [] for k in TERMS}
    for _ in range(states):
        q, dq, u = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n), rng.uniform(-20, 20, n)
        x = np.concatenate([q, dq])
        for key, value in reference_terms(ref, data, q, dq, u).items():
            theirs[key].append(value)
        for key, value in zip(TERMS, (model.M(q), model.V(q, dq), model.G(q), model.f(x, u),
                                      model.A(x, u), model.B(x, u))):
            ours[key].append(value)
    return {k: relative_error(ours[k], theirs[k]) for k in TERMS}

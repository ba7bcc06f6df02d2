"""MuJoCo (``mujoco`` from PyPI) as an independent simulator of a URDF arm (tests and bench only).

:func:`mujoco_model` loads the same URDF ``python -m derive --urdf`` reads into MuJoCo:
inertias from the URDF's ``<inertial>`` (``inertiafromgeom="false"``), no
geometry (visuals and collision shapes dropped, so nothing can touch), no joint dynamics (the
``<dynamics>`` damping and friction dropped, as the frictionless armctl model), the joints
the armctl model locks made fixed, joint limits and contacts off (``mjDSBL_CONSTRAINT``,
``mjDSBL_CONTACT``; springs and dampers too), classical RK4 (``mjINT_RK4``) at the run's
``dt``. Each joint gets one actuator of zero gain whose activation ``act`` the C loop
(``bench/c/mujoco_loop.c``) uses as the integral state of ISMC (its ``act_dot`` comes from a
callback): the integral is then stepped by MuJoCo's own RK4, stage by stage, as the engine
steps its ``xi``.

:func:`replay` drives that model with given torques (``qfrc_applied``, held over each step)
from a given state and returns the joint angles at every step: the same torques as an
armctl run must give the same motion.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

__all__ = ["mujoco_model", "save", "joint_order", "replay"]


def _urdf_text(urdf: Path, locked) -> str:
    """The URDF without geometry or joint dynamics, the ``locked`` joints fixed."""
    root = ET.parse(urdf).getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for child in link.findall(tag):
                link.remove(child)
    for joint in root.iter("joint"):
        for tag in ("dynamics", "safety_controller", "calibration"):
            for child in joint.findall(tag):
                joint.remove(child)
        if joint.get("name") in set(locked):
            joint.set("type", "fixed")
            for tag in ("mimic", "limit", "axis"):
                for child in joint.findall(tag):
                    joint.remove(child)
    for child in root.findall("mujoco"):
        root.remove(child)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler",
                  {"inertiafromgeom": "false", "fusestatic": "false", "discardvisual": "true",
                   "balanceinertia": "false", "angle": "radian"})
    return ET.tostring(root, encoding="unicode")


def mujoco_model(urdf: Path, locked, joints, dt: float, gravity: float):
    """The compiled ``MjModel`` of the module docstring.

    Parameters
    ----------
    urdf : Path
    locked : list of str
        Joints held at 0 (the armctl manifest's ``source.locked_joints``).
    joints : list of str
        The armctl model's joint names, in its order: one actuator each, in that order.
    dt : float
        Time step (s).
    gravity : float
        g (m/s^2), along -z of the URDF's base.

    The model is built through ``MjSpec`` and kept in binary (:func:`save`), never through
    saved MJCF text, which rounds the inertias to a few digits (3e-6 rad after 0.2 s on UR5).
    """
    import mujoco

    spec = mujoco.MjSpec.from_string(_urdf_text(Path(urdf), locked))
    for name in joints:
        act = spec.add_actuator()
        act.name, act.target, act.trntype = f"xi_{name}", name, mujoco.mjtTrn.mjTRN_JOINT
        act.dyntype, act.gaintype = mujoco.mjtDyn.mjDYN_USER, mujoco.mjtGain.mjGAIN_FIXED
        act.biastype, act.actdim = mujoco.mjtBias.mjBIAS_NONE, 1
        act.gainprm[0] = 0.0
    bits = mujoco.mjtDisableBit
    spec.option.timestep = float(dt)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.disableflags = int(bits.mjDSBL_CONSTRAINT | bits.mjDSBL_CONTACT
                                   | bits.mjDSBL_SPRING | bits.mjDSBL_DAMPER)
    spec.option.gravity = [0.0, 0.0, -float(gravity)]
    model = spec.compile()
    if model.na != len(joints):
        raise ValueError(f"MuJoCo's model has {model.na} activations for {len(joints)} joints")
    return model


def save(model, path: Path) -> Path:
    """``model`` in MuJoCo's binary format (``mj_saveModel``, every number kept), for the C
    loop's ``mj_loadModel``; written to a temporary name, then renamed."""
    import mujoco

    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    mujoco.mj_saveModel(model, str(tmp), None)
    tmp.rename(path)
    return path


def joint_order(model, joints) -> np.ndarray:
    """qpos address of each armctl joint (hinge joints: qpos and dof addresses coincide)."""
    import mujoco

    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in joints]
    if min(ids) < 0:
        raise ValueError(f"MuJoCo's model lacks joints {[j for j, i in zip(joints, ids) if i < 0]}")
    adr = model.jnt_qposadr[ids]
    if model.nq != len(joints) or model.nv != len(joints) or sorted(adr) != list(range(model.nq)):
        raise ValueError(f"MuJoCo's model has nq {model.nq}, nv {model.nv} for {len(joints)} "
                         "joints")
    return adr


def replay(model, joints, x0, u) -> np.ndarray:
    """Angles q (N+1, n) rad, in armctl's joint order, from ``x0 = [q, dq]`` (2n,) under the
    torques ``u`` (N, n) N m held over each step (``qfrc_applied``, ``mj_step`` with RK4)."""
    import mujoco

    data = mujoco.MjData(model)
    adr = joint_order(model, joints)
    n = len(joints)
    x0, u = np.asarray(x0, dtype=float), np.asarray(u, dtype=float)
    data.qpos[adr], data.qvel[adr] = x0[:n], x0[n:]
    out = np.empty((len(u) + 1, n))
    out[0] = data.qpos[adr]
    for k, tau in enumerate(u):
        data.qfrc_applied[adr] = tau
        mujoco.mj_step(model, data)
        out[k + 1] = data.qpos[adr]
    return out

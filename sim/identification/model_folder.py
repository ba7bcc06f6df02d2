"""The identified model folder: the model's URDF with the identified inertials, derived again.

A URDF model's folder carries the URDF it was derived from (``source.urdf``). The
identified folder is that URDF with, for every joint of the chain, the identified body
written as the ``<inertial>`` of the joint's child link (whose frame is the joint frame):
mass ``m``, centre of mass ``c = h / m`` as ``<origin xyz>``, and the inertia about it,

    I_c = J - m (|c|^2 1 - c c^T),

and the other links merged into that body left without one (their mass is in it), the
joint's ``<dynamics damping friction>`` the identified viscous and Coulomb friction. It is
derived by ``python -m derive`` in a separate process (``sim`` never imports ``derive`` or
SymPy; the command runs the derivation as ``armctl derive`` would), so the identified
model has the same functions, manifest and API as any derived one, and every study runs
on it. The armature, which URDF cannot hold, becomes the default of the parameters
``ia_i``. Then ``identification.json``, the report and the figures are added to the
folder and to its manifest's file list (with their SHA-256, as ``load_model`` checks),
and the folder is moved into place whole.
"""
from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

__all__ = ["ModelFolderError", "identified_urdf", "write_model_folder", "check_out_folder"]

MANIFEST = "manifest.json"


class ModelFolderError(ValueError):
    """The identified model folder cannot be written (one line)."""


def check_out_folder(out: Path) -> None:
    """Refuse an ``--out`` that is a file or a non-empty folder other than an earlier
    identified model (which is replaced whole), before any work."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ModelFolderError(f"--out {out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        try:
            manifest = json.loads((out / MANIFEST).read_text())
        except (OSError, ValueError):
            manifest = {}
        if not isinstance(manifest, dict) or "identification" not in manifest:
            raise ModelFolderError(f"--out {out}: holds files and is not an identified model "
                                   "folder; choose an empty or new folder")
        listed = set(manifest.get("files", {})) | {MANIFEST}
        foreign = sorted(p.name for p in out.iterdir() if p.name not in listed)
        if foreign:
            raise ModelFolderError(f"--out {out}: holds {out / foreign[0]}, which is not part "
                                   "of its identified model; choose another folder")


def _body(pi_body):
    m, hx, hy, hz, xx, xy, yy, xz, yz, zz = pi_body
    c = np.array([hx, hy, hz]) / m
    J = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return m, c, J - m * (c @ c * np.eye(3) - np.outer(c, c))


def identified_urdf(text: str, manifest: dict, pi) -> bytes:
    """The URDF ``text`` with the identified bodies and friction of ``pi`` (module
    docstring) for the chain ``manifest`` describes."""
    root = ET.fromstring(text)
    links = {el.get("name"): el for el in root.findall("link")}
    joints = {el.get("name"): el for el in root.findall("joint")}
    n = manifest["links"]
    # a URDF chain's joints, or the joints of a planar arm's URDF (its manifest's source)
    for i, joint in enumerate(manifest.get("joints") or manifest["source"]["joints"]):
        m, c, Ic = _body(pi[10 * i: 10 * i + 10])
        child, *merged = joint["links"]
        for name in joint["links"]:
            for old in links[name].findall("inertial"):
                links[name].remove(old)
        inertial = ET.SubElement(links[child], "inertial")
        ET.SubElement(inertial, "origin", xyz=" ".join(repr(float(v)) for v in c), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(float(m)))
        ET.SubElement(inertial, "inertia", ixx=repr(float(Ic[0, 0])), ixy=repr(float(Ic[0, 1])),
                      ixz=repr(float(Ic[0, 2])), iyy=repr(float(Ic[1, 1])),
                      iyz=repr(float(Ic[1, 2])), izz=repr(float(Ic[2, 2])))
        element = joints[joint["name"]]
        for old in element.findall("dynamics"):
            element.remove(old)
        ET.SubElement(element, "dynamics", damping=repr(float(pi[10 * n + i])),
                      friction=repr(float(pi[11 * n + i])))
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_model_folder(out: Path, model, folder: Path, pi, name: str, extra) -> None:
    """Derive the identified model into ``out`` (module docstring) from ``model``, loaded from
    ``folder``; ``extra(folder)`` writes the added files there and returns their names."""
    out = Path(out).absolute()
    check_out_folder(out)
    source = model.manifest.get("source", {})
    copy = source.get("copy")
    folder = Path(folder)
    if not copy or not (folder / copy).is_file():
        raise ModelFolderError(f"--model {model.name}: its folder holds no source URDF (derive "
                               "it again with this armctl); cannot write the identified model")
    work = out.parent / f".{out.name}.identify-tmp"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    try:
        urdf = work / "identified.urdf"
        urdf.write_bytes(identified_urdf((folder / copy).read_text(encoding="utf-8"),
                                         model.manifest, pi))
        target = work / "model"
        command = [sys.executable, "-m", "derive", "--urdf", str(urdf), "--base", source["base"],
                   "--tip", source["tip"], "--name", name, "--out", str(target), "--quiet"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
            raise ModelFolderError(f"deriving the identified model failed: {last}")
        manifest = json.loads((target / MANIFEST).read_text())
        _set_armature(manifest, pi)
        for file_name in extra(target):
            manifest["files"][file_name] = _sha256(target / file_name)
        manifest["identification"] = {"file": "identification.json", "from_model": model.name,
                                      "from_urdf_sha256": source.get("urdf_sha256")}
        (target / MANIFEST).write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        if out.exists():
            old = out.parent / f".{out.name}.identify-old"
            shutil.rmtree(old, ignore_errors=True)
            out.rename(old)
            target.rename(out)
            shutil.rmtree(old)
        else:
            target.rename(out)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _set_armature(manifest: dict, pi) -> None:
    """The identified armature as the default of ``ia_i`` and in the regressor's nominal."""
    n = manifest["links"]
    values = {f"ia{i + 1}": float(pi[12 * n + i]) for i in range(n)}
    for entry in manifest["parameters"]:
        if entry["name"] in values:
            entry["default"] = values[entry["name"]]
    for i, entry in enumerate(manifest["regressor"]["parameters"][12 * n:]):
        entry["nominal"] = values[f"ia{i + 1}"]

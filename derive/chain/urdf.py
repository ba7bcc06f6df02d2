"""Read a URDF file into plain data (standard library XML, no ROS, no SymPy).

Only what the dynamics need is read: each ``<link>``'s ``<inertial>`` and each
``<joint>``'s type, parent, child, ``<origin xyz rpy>``, ``<axis>``,
``<limit effort velocity lower upper>``, ``<dynamics damping friction>`` and
``<mimic>``. Visual, collision, transmission and gazebo elements are ignored.

Every error is a :class:`UrdfError` with one line that names the file and the
element (``joint 'elbow' <origin xyz>``) and what was wrong.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from derive.chain.frames import Inertial, Transform

__all__ = ["UrdfError", "Joint", "Link", "Robot", "read_urdf", "parse_urdf", "JOINT_TYPES"]

#: Every joint type URDF defines; the chain accepts the first four.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


class UrdfError(ValueError):
    """A URDF that cannot be read or does not describe a valid model (one-line message)."""


@dataclass(frozen=True)
class Limit:
    """``<limit>``: effort (N m or N), velocity (rad/s or m/s), lower/upper (rad or m);
    None where the URDF gives none (``continuous`` joints have no position limits)."""

    effort: float | None = None
    velocity: float | None = None
    lower: float | None = None
    upper: float | None = None


@dataclass(frozen=True)
class Joint:
    """One ``<joint>``; ``origin`` maps the child link's frame into the parent's at q = 0,
    ``axis`` is a unit vector in the child frame; ``damping`` (N m s/rad or N s/m) and
    ``friction`` (N m or N) from ``<dynamics>``, 0 when absent."""

    name: str
    type: str
    parent: str
    child: str
    origin: Transform
    axis: np.ndarray
    limit: Limit
    damping: float
    friction: float
    mimic: str | None


@dataclass(frozen=True)
class Link:
    """One ``<link>``; ``inertial`` in the link frame (zero mass when absent).

    ``problem`` says why the inertia is not physical (a tensor that is not positive
    definite), or is None. It is refused only for a link whose body moves with the chain
    (:func:`derive.chain.extract.extract_chain`): a link that stays with the fixed base never enters
    the dynamics, and real robots' files carry such links (e.g. Tiago's antennas)."""

    name: str
    inertial: Inertial
    problem: str | None = None


@dataclass(frozen=True)
class Robot:
    """A parsed URDF: links by name, joints in file order."""

    name: str
    source: str
    links: dict
    joints: tuple


def _numbers(text: str | None, count: int, where: str, default: str) -> np.ndarray:
    text = default if text is None else text
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise UrdfError(f"{where}: expected {count} numbers, got {text!r}") from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise UrdfError(f"{where}: expected {count} finite numbers, got {text!r}")
    return np.array(values)


def _number(element, attribute: str, where: str, default: float | None = None) -> float | None:
    text = element.get(attribute) if element is not None else None
    if text is None:
        return default
    return float(_numbers(text, 1, f"{where} {attribute}", "")[0])


def _origin(element, where: str) -> Transform:
    origin = element.find("origin")
    if origin is None:
        return Transform.identity()
    return Transform.from_origin(_numbers(origin.get("xyz"), 3, f"{where} <origin xyz>", "0 0 0"),
                                 _numbers(origin.get("rpy"), 3, f"{where} <origin rpy>", "0 0 0"))


def _inertial(link, where: str) -> tuple[Inertial, str | None]:
    """The link's inertial and, for a tensor that is not positive definite, the problem."""
    element = link.find("inertial")
    if element is None:
        return Inertial.zero(), None
    mass_el = element.find("mass")
    if mass_el is None or mass_el.get("value") is None:
        raise UrdfError(f"{where} <inertial>: missing <mass value>")
    mass = _number(mass_el, "value", f"{where} <mass>")
    inertia = element.find("inertia")
    names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    if inertia is None:
        raise UrdfError(f"{where} <inertial>: missing <inertia>")
    xx, xy, xz, yy, yz, zz = (_number(inertia, k, f"{where} <inertia>", 0.0) for k in names)
    I_frame = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    if mass < 0:
        raise UrdfError(f"{where} <mass value>: {mass!r} kg is negative")
    if mass == 0:
        if np.any(I_frame):
            raise UrdfError(f"{where} <inertial>: zero mass with a non-zero <inertia>")
        return Inertial.zero(), None
    eig = np.linalg.eigvalsh(I_frame)
    problem = None
    if eig.min() <= 0 and np.any(I_frame):  # an all-zero tensor is a point mass
        problem = (f"{where} <inertia>: not positive definite (eigenvalues "
                   f"{', '.join(f'{v:.6g}' for v in eig)} kg m^2)")
    T = _origin(element, f"{where} <inertial>")
    return Inertial(mass, T.p, T.R @ I_frame @ T.R.T), problem


def _joint(element, where: str, links: dict) -> Joint:
    name = element.get("name")
    kind = element.get("type")
    if kind not in JOINT_TYPES:
        raise UrdfError(f"{where} type: {kind!r} is not a URDF joint type {list(JOINT_TYPES)}")
    ends = {}
    for end in ("parent", "child"):
        tag = element.find(end)
        link = tag.get("link") if tag is not None else None
        if link is None:
            raise UrdfError(f"{where}: missing <{end} link>")
        if link not in links:
            raise UrdfError(f"{where} <{end} link>: no link named {link!r}")
        ends[end] = link
    axis = _numbers(element.find("axis").get("xyz") if element.find("axis") is not None else None,
                    3, f"{where} <axis xyz>", "1 0 0")
    norm = float(np.linalg.norm(axis))
    if kind in ("revolute", "continuous", "prismatic") and norm == 0:
        raise UrdfError(f"{where} <axis xyz>: the axis must not be zero")
    limit_el = element.find("limit")
    lw = f"{where} <limit>"
    limit = Limit(effort=_number(limit_el, "effort", lw), velocity=_number(limit_el, "velocity", lw),
                  lower=None if kind == "continuous" else _number(limit_el, "lower", lw),
                  upper=None if kind == "continuous" else _number(limit_el, "upper", lw))
    if limit.lower is not None and limit.upper is not None and limit.lower > limit.upper:
        raise UrdfError(f"{lw}: lower {limit.lower!r} > upper {limit.upper!r}")
    dyn = element.find("dynamics")
    damping = _number(dyn, "damping", f"{where} <dynamics>", 0.0)
    friction = _number(dyn, "friction", f"{where} <dynamics>", 0.0)
    for key, value in (("damping", damping), ("friction", friction)):
        if value < 0:
            raise UrdfError(f"{where} <dynamics {key}>: {value!r} is negative")
    mimic = element.find("mimic")
    return Joint(name=name, type=kind, parent=ends["parent"], child=ends["child"],
                 origin=_origin(element, where), axis=axis / norm if norm else axis, limit=limit,
                 damping=damping, friction=friction,
                 mimic=None if mimic is None else mimic.get("joint", ""))


def _named(root, tag: str, source: str):
    """``(name, element)`` of every ``<tag>`` child of ``root``, names present and unique."""
    seen = set()
    for element in root.findall(tag):
        name = element.get("name")
        if not name:
            raise UrdfError(f"{source}: a <{tag}> has no name")
        if name in seen:
            raise UrdfError(f"{source}: {tag} {name!r} is defined twice")
        seen.add(name)
        yield name, element


def parse_urdf(text: str, source: str = "<string>") -> Robot:
    """Parse URDF ``text``; ``source`` names it in error messages."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        raise UrdfError(f"{source}: malformed XML ({err})") from None
    if root.tag != "robot":
        raise UrdfError(f"{source}: the root element is <{root.tag}>, not <robot>")
    links = {}
    for name, element in _named(root, "link", source):
        links[name] = Link(name, *_inertial(element, f"{source}: link {name!r}"))
    joints = [_joint(element, f"{source}: joint {name!r}", links)
              for name, element in _named(root, "joint", source)]
    if not links:
        raise UrdfError(f"{source}: no <link> elements")
    return Robot(name=root.get("name") or "robot", source=source, links=links,
                 joints=tuple(joints))


def read_urdf(path) -> Robot:
    """Read and parse the URDF file at ``path``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UrdfError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise UrdfError(f"{path}: cannot read ({err.__class__.__name__}: {err})") from None
    return parse_urdf(text, str(path))

"""Read a URDF file into plain data (standard library XML, no ROS, no SymPy).

Only what the dynamics need is read: each ``<link>``'s ``<inertial>`` and each
``<joint>``'s type, parent, child, ``<origin xyz rpy>``, ``<axis>``,
``<limit effort velocity lower upper>``, ``<dynamics damping friction>`` and
``<mimic>``. Visual, collision, transmission and gazebo elements are ignored.

Every error is a :class:`UrdfError` with one line that names the file and the
element (``joint 'elbow' <origin xyz>``) and what was wrong. The file is read with a size
limit (:data:`armctl.base.bounded.MAX_URDF`) and parsed with line numbers
(:mod:`derive.chain.markup`). What is dubious rather than wrong becomes a note of
:attr:`Robot.notes`, with its line: an element or attribute URDF does not define, a moving
joint without ``<limit>``. Numbers are checked for what they mean: effort and velocity
limits >= 0, inertias physical, masses, inertias, lengths and axes within
:data:`derive.chain.physical.RANGES` unless ``force``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armctl.base.bounded import MAX_URDF, BoundedReadError, read_text
from derive.chain.frames import Inertial, Transform
from derive.chain.markup import MarkupError, parse_xml, unknown_markup
from derive.chain.physical import inertia_problem, out_of_range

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
    line: int | None = None


@dataclass(frozen=True)
class Link:
    """One ``<link>``; ``inertial`` in the link frame (zero mass when absent).

    ``problem`` says why the inertia is not physical (a negative principal moment, or the
    triangle inequality broken: :func:`derive.chain.physical.inertia_problem`), or is None.
    It is refused only for a link whose body moves with the chain
    (:func:`derive.chain.extract.extract_chain`): a link that stays with the fixed base never
    enters the dynamics, and real robots' files carry such links (e.g. Tiago's antennas).
    ``has_inertial`` says whether the link has an ``<inertial>``; ``line`` is its line."""

    name: str
    inertial: Inertial
    problem: str | None = None
    has_inertial: bool = True
    line: int | None = None


@dataclass(frozen=True)
class Robot:
    """A parsed URDF: links by name, joints in file order; ``notes`` says what is dubious
    (each with its line), for the caller to warn of, or refuse with ``--strict``."""

    name: str
    source: str
    links: dict
    joints: tuple
    notes: tuple = ()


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


class _Reader:
    """Reads elements of one file: ``force`` lifts the physical ranges."""

    def __init__(self, source: str, lines: dict, force: bool):
        self.source, self.lines, self.force = source, lines, force
        self.notes: list[str] = []

    def ranged(self, quantity: str, values, where: str):
        problem = None if self.force else out_of_range(quantity, values)
        if problem:
            raise UrdfError(f"{where}: {problem}")
        return values

    def origin(self, element, where: str) -> Transform:
        origin = element.find("origin")
        if origin is None:
            return Transform.identity()
        xyz = _numbers(origin.get("xyz"), 3, f"{where} <origin xyz>", "0 0 0")
        self.ranged("length", xyz, f"{where} <origin xyz>")
        return Transform.from_origin(xyz, _numbers(origin.get("rpy"), 3, f"{where} <origin rpy>",
                                                   "0 0 0"))

    def inertial(self, link, where: str) -> tuple[Inertial, str | None]:
        """The link's inertial and, for a tensor that is not physical, the problem."""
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
        self.ranged("mass", mass, f"{where} <mass value>")
        self.ranged("inertia", I_frame, f"{where} <inertia>")
        if mass == 0:
            if np.any(I_frame):
                raise UrdfError(f"{where} <inertial>: zero mass with a non-zero <inertia>")
            return Inertial.zero(), None
        problem = inertia_problem(I_frame)
        if problem:
            problem = f"{where} <inertia>: not a physical inertia: {problem}"
        T = self.origin(element, f"{where} <inertial>")
        return Inertial(mass, T.p, T.R @ I_frame @ T.R.T), problem

    def joint(self, element, where: str, links: dict) -> Joint:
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
        axis_el = element.find("axis")
        axis = _numbers(axis_el.get("xyz") if axis_el is not None else None,
                        3, f"{where} <axis xyz>", "1 0 0")
        largest = float(np.max(np.abs(axis)))
        moving = kind in ("revolute", "continuous", "prismatic")
        if moving and largest == 0:
            raise UrdfError(f"{where} <axis xyz>: the axis must not be zero")
        if moving:
            self.ranged("axis", axis, f"{where} <axis xyz>")
        if largest:  # scaled first: no overflow or underflow for any finite axis
            axis = axis / largest
            axis = axis / float(np.linalg.norm(axis))
        limit_el = element.find("limit")
        lw = f"{where} <limit>"
        limit = Limit(effort=_number(limit_el, "effort", lw),
                      velocity=_number(limit_el, "velocity", lw),
                      lower=None if kind == "continuous" else _number(limit_el, "lower", lw),
                      upper=None if kind == "continuous" else _number(limit_el, "upper", lw))
        for key in ("effort", "velocity"):
            value = getattr(limit, key)
            if value is not None and value < 0:
                raise UrdfError(f"{lw[:-1]} {key}>: {value!r} is negative; a limit is a "
                                "magnitude (|u| or |dq| at most this), give it >= 0")
        if limit.lower is not None and limit.upper is not None and limit.lower > limit.upper:
            raise UrdfError(f"{lw}: lower {limit.lower!r} > upper {limit.upper!r}")
        line = self.lines.get(element)
        if kind in ("revolute", "prismatic") and limit_el is None:
            self.notes.append(f"line {line}: joint {name!r} is {kind} without <limit>, which "
                              "URDF requires; assumed: no effort, velocity or position limit")
        dyn = element.find("dynamics")
        damping = _number(dyn, "damping", f"{where} <dynamics>", 0.0)
        friction = _number(dyn, "friction", f"{where} <dynamics>", 0.0)
        for key, value in (("damping", damping), ("friction", friction)):
            if value < 0:
                raise UrdfError(f"{where} <dynamics {key}>: {value!r} is negative")
        mimic = element.find("mimic")
        return Joint(name=name, type=kind, parent=ends["parent"], child=ends["child"],
                     origin=self.origin(element, where), axis=axis, limit=limit,
                     damping=damping, friction=friction,
                     mimic=None if mimic is None else mimic.get("joint", ""), line=line)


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


def parse_urdf(text: str, source: str = "<string>", force: bool = False) -> Robot:
    """Parse URDF ``text``; ``source`` names it in error messages; ``force`` accepts values
    beyond the physical ranges (:mod:`derive.chain.physical`)."""
    try:
        root, lines = parse_xml(text, source)
    except MarkupError as err:
        raise UrdfError(str(err)) from None
    if root.tag != "robot":
        raise UrdfError(f"{source}: the root element is <{root.tag}>, not <robot>")
    reader = _Reader(source, lines, force)
    links = {}
    for name, element in _named(root, "link", source):
        links[name] = Link(name, *reader.inertial(element, f"{source}: link {name!r}"),
                           has_inertial=element.find("inertial") is not None,
                           line=lines.get(element))
    joints = [reader.joint(element, f"{source}: joint {name!r}", links)
              for name, element in _named(root, "joint", source)]
    if not links:
        raise UrdfError(f"{source}: no <link> elements")
    return Robot(name=root.get("name") or "robot", source=source, links=links,
                 joints=tuple(joints), notes=(*unknown_markup(root, lines), *reader.notes))


def read_urdf(path, force: bool = False) -> Robot:
    """Read (at most :data:`~armctl.base.bounded.MAX_URDF` bytes) and parse the URDF file at
    ``path``."""
    path = Path(path)
    try:
        text = read_text(path, MAX_URDF)
    except FileNotFoundError:
        raise UrdfError(f"{path}: no such file") from None
    except BoundedReadError as err:
        raise UrdfError(str(err)) from None
    except OSError as err:
        raise UrdfError(f"{path}: cannot read ({err.__class__.__name__}: {err})") from None
    return parse_urdf(text, str(path), force=force)

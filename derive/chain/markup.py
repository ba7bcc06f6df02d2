"""URDF as XML: read with line numbers and limits, and checked against the elements URDF knows.

:func:`parse_xml` builds an ``ElementTree`` with expat, remembering the line of every element,
refusing a ``<!DOCTYPE>`` (a URDF has none, so no DTD or entity is ever read) and a document
nested deeper than :data:`armctl.base.bounded.MAX_DEPTH` elements. :func:`unknown_markup`
lists the elements and attributes inside ``<robot>``, ``<link>``, ``<joint>`` and
``<inertial>`` (and the elements the dynamics read) that URDF does not define, each with its
line: a misspelt ``<inertail>`` would otherwise make a link massless without a word.
Elements and attributes with a namespace prefix (``xacro:``), and the extension elements
``<gazebo>``, ``<transmission>``, ``<ros2_control>``, ``<sensor>``, ``<material>``,
``<visual>``, ``<collision>``, are not looked into.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from xml.parsers import expat

from armctl.base.bounded import MAX_DEPTH

__all__ = ["parse_xml", "unknown_markup", "MarkupError", "CHILDREN", "ATTRIBUTES"]


class MarkupError(ValueError):
    """XML that is malformed, declares a DOCTYPE or nests too deep (one line)."""


#: The child elements URDF defines for each element this package reads.
CHILDREN = {
    "robot": {"link", "joint", "material", "transmission", "gazebo", "ros2_control", "sensor"},
    "link": {"inertial", "visual", "collision"},
    "joint": {"origin", "parent", "child", "axis", "calibration", "dynamics", "limit", "mimic",
              "safety_controller"},
    "inertial": {"origin", "mass", "inertia"},
}
#: The attributes URDF defines for each element this package reads.
ATTRIBUTES = {
    "robot": {"name", "version"},
    "link": {"name", "type"},
    "joint": {"name", "type"},
    "inertial": set(),
    "origin": {"xyz", "rpy"},
    "mass": {"value"},
    "inertia": {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"},
    "parent": {"link"},
    "child": {"link"},
    "axis": {"xyz"},
    "calibration": {"rising", "falling", "reference_position"},
    "dynamics": {"damping", "friction"},
    "limit": {"effort", "velocity", "lower", "upper"},
    "mimic": {"joint", "multiplier", "offset"},
    "safety_controller": {"soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"},
}


def parse_xml(text: str, source: str) -> tuple[ET.Element, dict]:
    """The root element of ``text`` and the line of each element (element -> line)."""
    parser = expat.ParserCreate()
    builder = ET.TreeBuilder()
    lines: dict = {}
    depth = [0]

    def start(tag, attrs):
        depth[0] += 1
        if depth[0] > MAX_DEPTH:
            raise MarkupError(f"{source}: line {parser.CurrentLineNumber}: elements nested more "
                              f"than {MAX_DEPTH} deep")
        lines[builder.start(tag, attrs)] = parser.CurrentLineNumber

    def end(tag):
        depth[0] -= 1
        builder.end(tag)

    def doctype(*_):
        raise MarkupError(f"{source}: line {parser.CurrentLineNumber}: a <!DOCTYPE> (a URDF has "
                          "none; armctl reads no DTD or entity)")

    parser.StartElementHandler, parser.EndElementHandler = start, end
    parser.CharacterDataHandler = builder.data
    parser.StartDoctypeDeclHandler = doctype
    try:
        parser.Parse(text, True)
    except expat.ExpatError as err:
        raise MarkupError(f"{source}: malformed XML ({err})") from None
    return builder.close(), lines


def _extension(name: str) -> bool:
    return ":" in name


def unknown_markup(root: ET.Element, lines: dict) -> list[str]:
    """``"line L: <link> 'x' holds <inertail>, which URDF does not define"``-style notes
    for every unknown element or attribute (see the module docstring), in document order."""
    notes = []

    def visit(element, label):
        tag = element.tag
        unknown = [a for a in element.attrib
                   if not _extension(a) and a not in ATTRIBUTES.get(tag, {a})]
        if unknown:
            notes.append(f"line {lines.get(element, '?')}: {label} has the attribute"
                         f"{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}, "
                         f"which URDF does not define for <{tag}> (it takes "
                         f"{', '.join(sorted(ATTRIBUTES[tag])) or 'none'})")
        known = CHILDREN.get(tag)
        for child in element:
            if _extension(child.tag):
                continue
            if known is not None and child.tag not in known:
                notes.append(f"line {lines.get(child, '?')}: {label} holds <{child.tag}>, which "
                             f"URDF does not define there (it takes "
                             f"{', '.join(f'<{k}>' for k in sorted(known))})")
            elif known is not None and child.tag in ATTRIBUTES:
                name = child.get("name")
                visit(child, f"<{child.tag} name={name!r}>" if name else f"{label} <{child.tag}>")

    visit(root, "<robot>")
    return notes

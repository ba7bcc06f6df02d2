"""Pick a serial chain out of a URDF tree and merge everything rigid into its bodies.

The chain runs from ``base`` (default: the tree's root link) down to ``tip``
(default: the end of the tree's only line of moving joints). A leaf reached only through
fixed joints (a tool frame beside the gripper's joint) is no branch: it is merged into the
body it hangs from, as Pinocchio does. Only where two subtrees each hold a moving joint
does the tree branch, and then ``--tip`` must say which way. Below the last moving joint,
the tip is the one leaf there, or, with several fixed leaves, the last moving joint's link.
Its moving joints are the revolute, continuous and prismatic joints on that path,
in order; ``q_i`` is joint ``i``'s URDF position (rad or m, 0 at the URDF's zero
configuration).

Every other joint is *locked at 0*: fixed joints, and moving joints off the path
(the second arm of a two-armed robot, the fingers of a hand when ``--tip`` is the
wrist). Links that a locked joint attaches to a moving body are merged into that
body (mass, centre of mass and inertia by the parallel-axis theorem), so a locked
hand still loads the wrist. Links attached to the base or above it do not move and
drop out. The world frame is the root link's frame; gravity acts along its -z.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from derive.chain.frames import Inertial, Transform, combine_inertials
from derive.chain.urdf import Joint, Limit, Robot, UrdfError

__all__ = ["ChainJoint", "SerialChain", "extract_chain", "MOVING_TYPES"]

#: URDF joint types that become a coordinate of the chain.
MOVING_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class ChainJoint:
    """Joint ``i`` of the chain and the rigid body it moves.

    Attributes
    ----------
    origin : Transform
        The joint frame at ``q_i = 0`` in the previous body's frame (the world frame
        for the first joint).
    axis : ndarray (3,)
        Unit axis in the joint frame: rotation axis, or direction of travel.
    prismatic : bool
        Whether ``q_i`` is a displacement (m) rather than an angle (rad).
    body : Inertial
        Everything the joint moves rigidly, in the joint frame.
    links : tuple of str
        The URDF links merged into ``body``, the joint's child link first.
    """

    name: str
    type: str
    origin: Transform
    axis: np.ndarray
    body: Inertial
    links: tuple
    limit: Limit
    damping: float
    friction: float

    @property
    def prismatic(self) -> bool:
        return self.type == "prismatic"


@dataclass(frozen=True)
class SerialChain:
    """The chain ``base -> joints[0] -> ... -> joints[n-1] -> tip``.

    ``tip_frame`` is the tip link's frame in the last body's frame; ``locked`` names
    every non-fixed URDF joint held at 0.
    """

    robot: str
    base: str
    tip: str
    joints: tuple
    tip_frame: Transform
    locked: tuple
    notes: tuple = ()

    @property
    def n(self) -> int:
        return len(self.joints)


def _tree(robot: Robot):
    parent_of, children = {}, {name: [] for name in robot.links}
    for joint in robot.joints:
        if joint.child in parent_of:
            raise UrdfError(f"{robot.source}: link {joint.child!r} has two parents (joints "
                            f"{parent_of[joint.child].name!r} and {joint.name!r})")
        parent_of[joint.child] = joint
        children[joint.parent].append(joint)
    roots = [name for name in robot.links if name not in parent_of]
    if len(roots) != 1:
        raise UrdfError(f"{robot.source}: expected one root link, found {len(roots)}"
                        + (f" ({', '.join(roots)})" if roots else " (the joints form a loop)"))
    reached, stack = set(), [roots[0]]
    while stack:
        link = stack.pop()
        reached.add(link)
        stack.extend(j.child for j in children[link])
    if len(reached) != len(robot.links):
        loose = sorted(set(robot.links) - reached)
        raise UrdfError(f"{robot.source}: links {loose} are not connected to the root "
                        f"{roots[0]!r} (a loop?)")
    return roots[0], parent_of, children


def _below(link: str, children: dict) -> list[str]:
    """Links of the subtree under ``link`` (itself included), depth first in file order."""
    out, stack = [], [link]
    while stack:
        here = stack.pop()
        out.append(here)
        stack.extend(reversed([j.child for j in children[here]]))
    return out


def _moves(link: str, children: dict) -> bool:
    """Whether the subtree under ``link`` holds a moving joint."""
    return any(joint.type in MOVING_TYPES for here in _below(link, children)
               for joint in children[here])


def _default_tip(robot: Robot, base: str, children: dict) -> str:
    here = base
    while True:
        moving = [j for j in children[here] if j.type in MOVING_TYPES or _moves(j.child, children)]
        if len(moving) > 1:
            leaves = [link for j in moving for link in _below(j.child, children)
                      if not children[link]]
            raise UrdfError(f"{robot.source}: the tree branches at link {here!r} into the "
                            f"leaves {', '.join(leaves)} (each beyond a moving joint); choose "
                            "the chain's end with --tip")
        if not moving:
            break
        here = moving[0].child
    leaves = [link for link in _below(here, children) if not children[link]]
    return leaves[0] if len(leaves) == 1 else here


def _rigid(start: str, skip: Joint | None, children: dict) -> dict[str, Transform]:
    """Links rigidly attached to ``start`` (every joint at 0, ``skip`` cut), with their
    frames in ``start``'s frame."""
    frames, stack = {start: Transform.identity()}, [start]
    while stack:
        here = stack.pop()
        for joint in children[here]:
            if joint is skip:
                continue
            frames[joint.child] = frames[here] @ joint.origin
            stack.append(joint.child)
    return frames


def _check_link(robot: Robot, flag: str, name: str | None) -> None:
    if name is not None and name not in robot.links:
        raise UrdfError(f"{flag}: no link named {name!r} in {robot.source}; links: "
                        f"{', '.join(robot.links)}")


def extract_chain(robot: Robot, base: str | None = None, tip: str | None = None) -> SerialChain:
    """The serial chain from ``base`` to ``tip`` (see module docstring).

    Raises
    ------
    UrdfError
        Unknown links, a tip not below the base, a branching tree without ``tip``,
        a floating, planar or mimic joint on the chain, or no moving joint on it.
    """
    _check_link(robot, "--base", base)
    _check_link(robot, "--tip", tip)
    root, parent_of, children = _tree(robot)
    base = root if base is None else base
    tip = _default_tip(robot, base, children) if tip is None else tip
    path, here = [], tip
    while here != base:
        if here not in parent_of:
            raise UrdfError(f"--tip: link {tip!r} is not below --base link {base!r} "
                            f"in {robot.source}")
        path.append(parent_of[here])
        here = parent_of[here].parent
    path.reverse()
    for joint in path:
        if joint.type in ("floating", "planar"):
            raise UrdfError(f"{robot.source}: joint {joint.name!r} on the chain is {joint.type}; "
                            f"a chain joint must be one of {list(MOVING_TYPES)} or fixed")
        if joint.type != "fixed" and joint.mimic is not None:
            raise UrdfError(f"{robot.source}: joint {joint.name!r} <mimic joint="
                            f"{joint.mimic!r}>: mimic joints are not supported on the chain")
    moving = [j for j in path if j.type in MOVING_TYPES]
    if not moving:
        raise UrdfError(f"{robot.source}: no revolute, continuous or prismatic joint between "
                        f"--base {base!r} and --tip {tip!r}")

    world = Transform.identity()
    here = base
    while here != root:  # the base's pose in the root frame, joints above it locked at 0
        joint = parent_of[here]
        world = joint.origin @ world
        here = joint.parent
    previous = world @ _rigid(base, moving[0], children)[moving[0].parent]
    joints, notes = [], []
    for k, joint in enumerate(moving):
        child = robot.links[joint.child]
        if not child.has_inertial:
            notes.append(f"line {child.line}: link {child.name!r}, which joint {joint.name!r} "
                         "moves, has no <inertial>: it adds no mass (a misspelt tag?)")
        after = moving[k + 1] if k + 1 < len(moving) else None
        frames = _rigid(joint.child, after, children)
        for name in frames:  # these links move with the chain: their inertia must be physical
            if robot.links[name].problem is not None:
                raise UrdfError(robot.links[name].problem)
        body = combine_inertials([robot.links[name].inertial.moved(T)
                                  for name, T in frames.items()])
        joints.append(ChainJoint(
            name=joint.name, type=joint.type,
            origin=previous @ joint.origin, axis=joint.axis, body=body, links=tuple(frames),
            limit=joint.limit, damping=joint.damping, friction=joint.friction))
        previous = frames[after.parent] if after is not None else frames[tip]
    on_chain = {j.name for j in moving}
    locked = tuple(j.name for j in robot.joints if j.type != "fixed" and j.name not in on_chain)
    return SerialChain(robot=robot.name, base=base, tip=tip, joints=tuple(joints),
                       tip_frame=previous, locked=locked, notes=tuple(notes))

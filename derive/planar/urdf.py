"""The planar arm of uniform rods (:mod:`derive.planar.arm`) written as a URDF.

Rod ``i`` is link ``link<i>``: its frame sits at joint ``i``, the rod lies along its
+x, centre of mass at ``l_i / 2``, inertia ``m_i l_i^2 / 12`` about y and z. The arm
moves in the x-z plane: every joint turns about -y, so ``q1`` lifts link 1 from the
horizontal +x towards +z and gravity acts along -z, as the planar model's -y. A
massless link ``tip`` marks the end of the last rod (where the payload sits).

``ixx``, the inertia about the rod's own axis, never enters a planar motion; a
thin-rod value ``m_i (l_i / 100)^2 / 2`` keeps the tensor positive definite. With
``q1_zero`` hanging or upright (:data:`derive.planar.arm.Q1_ZEROS`) joint 1's origin is
pitched so that ``q1 = 0`` points down or up. The planar model folders carry this URDF
(``source.urdf``): an identified planar arm is written into it and derived as a chain.
``models/paper_arm2.urdf`` is ``planar_urdf(2)`` (a test keeps them equal).
"""
from __future__ import annotations

import sympy as sp

from derive.planar.arm import DEFAULT_PARAMETERS, Q1_ZEROS

__all__ = ["planar_urdf"]


def planar_urdf(n: int = 2, values: dict | None = None, name: str | None = None,
                q1_zero: str = "horizontal") -> str:
    """URDF text of the ``n``-link planar arm at ``values`` (``m1..mn``, ``l1..ln``; default
    :data:`derive.planar.arm.DEFAULT_PARAMETERS`, or 1 kg and 0.5 m per rod beyond those),
    ``q1`` measured from ``q1_zero``."""
    if q1_zero not in Q1_ZEROS:
        raise ValueError(f"q1_zero must be one of {list(Q1_ZEROS)}, got {q1_zero!r}")
    # a turn of theta0 about the joint axis -y is a pitch of -theta0 about +y
    pitch = float(-sp.N(Q1_ZEROS[q1_zero], 17)) if q1_zero != "horizontal" else 0.0
    values = dict(values if values is not None else DEFAULT_PARAMETERS.get(n, {}))
    m = [float(values.get(f"m{i}", 1.0)) for i in range(1, n + 1)]
    l = [float(values.get(f"l{i}", 0.5)) for i in range(1, n + 1)]
    name = name or ("paper_arm2" if n == 2 and values == DEFAULT_PARAMETERS[2] else f"planar{n}")
    lines = ['<?xml version="1.0"?>',
             f"<!-- {n}-link planar arm of uniform rods: derive/planar/urdf.py -->",
             f'<robot name="{name}">', '  <link name="base"/>']
    parent, offset, rpy = "base", 0.0, f"0 {pitch!r} 0" if pitch else "0 0 0"
    for i in range(n):
        mass, length = m[i], l[i]
        lines += [
            f'  <joint name="joint{i + 1}" type="continuous">',
            f'    <parent link="{parent}"/>', f'    <child link="link{i + 1}"/>',
            f'    <origin xyz="{offset!r} 0 0" rpy="{rpy if i == 0 else "0 0 0"}"/>',
            '    <axis xyz="0 -1 0"/>',
            "  </joint>",
            f'  <link name="link{i + 1}">', "    <inertial>",
            f'      <origin xyz="{length / 2!r} 0 0" rpy="0 0 0"/>',
            f'      <mass value="{mass!r}"/>',
            f'      <inertia ixx="{mass * (length / 100) ** 2 / 2!r}" ixy="0" ixz="0" '
            f'iyy="{mass * length ** 2 / 12!r}" iyz="0" izz="{mass * length ** 2 / 12!r}"/>',
            "    </inertial>", "  </link>"]
        parent, offset = f"link{i + 1}", length
    lines += ['  <joint name="tip_joint" type="fixed">', f'    <parent link="{parent}"/>',
              '    <child link="tip"/>', f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/>',
              "  </joint>", '  <link name="tip"/>', "</robot>", ""]
    return "\n".join(lines)

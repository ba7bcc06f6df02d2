"""The planar arm of uniform rods (:mod:`derive.planar.arm`) written as a URDF.

Rod ``i`` is link ``link<i>``: its frame sits at joint ``i``, the rod lies along its
+x, centre of mass at ``l_i / 2``, inertia ``m_i l_i^2 / 12`` about y and z. The arm
moves in the x-z plane: every joint turns about -y, so ``q1`` lifts link 1 from the
horizontal +x towards +z and gravity acts along -z, as the planar model's -y. A
massless link ``tip`` marks the end of the last rod (where the payload sits).

``ixx``, the inertia about the rod's own axis, never enters a planar motion; a
thin-rod value ``m_i (l_i / 100)^2 / 2`` keeps the tensor positive definite.
``models/paper_arm2.urdf`` is ``planar_urdf(2)`` (a test keeps them equal).
"""
from __future__ import annotations

from derive.planar.arm import DEFAULT_PARAMETERS

__all__ = ["planar_urdf"]


def planar_urdf(n: int = 2, values: dict | None = None, name: str | None = None) -> str:
    """URDF text of the ``n``-link planar arm at ``values`` (``m1..mn``, ``l1..ln``; default
    :data:`derive.planar.arm.DEFAULT_PARAMETERS`, or 1 kg and 0.5 m per rod beyond those)."""
    values = dict(values if values is not None else DEFAULT_PARAMETERS.get(n, {}))
    m = [float(values.get(f"m{i}", 1.0)) for i in range(1, n + 1)]
    l = [float(values.get(f"l{i}", 0.5)) for i in range(1, n + 1)]
    name = name or ("paper_arm2" if n == 2 and values == DEFAULT_PARAMETERS[2] else f"planar{n}")
    lines = ['<?xml version="1.0"?>',
             f"<!-- {n}-link planar arm of uniform rods: derive/planar/urdf.py -->",
             f'<robot name="{name}">', '  <link name="base"/>']
    parent, offset = "base", 0.0
    for i in range(n):
        mass, length = m[i], l[i]
        lines += [
            f'  <joint name="joint{i + 1}" type="continuous">',
            f'    <parent link="{parent}"/>', f'    <child link="link{i + 1}"/>',
            f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/>', '    <axis xyz="0 -1 0"/>',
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

"""Symbols and runtime parameters of a serial chain read from a URDF.

The geometry and the inertias of the URDF are numbers baked into the generated
code; what may change at run time, without re-deriving, is the parameter vector

    p = [s1..sn, mp, g, b1..bn, fc1..fcn, ia1..ian]

- ``s_i`` (1): mass scale of body ``i``; its mass and inertia are multiplied by
  ``s_i``, its centre of mass stays where it is (kind ``"mass_scale"``, default 1);
- ``mp`` (kg): a point payload at the origin of the tip frame (kind ``"payload"``, 0);
- ``g`` (m/s^2): gravity along -z of the world frame (kind ``"gravity"``, 9.81);
- ``b_i`` (N m s/rad, or N s/m for a prismatic joint): viscous friction, default the
  URDF's ``<dynamics damping>`` (kind ``"viscous"``, may be 0);
- ``fc_i`` (N m, or N): Coulomb friction, default ``<dynamics friction>``
  (kind ``"coulomb"``, may be 0);
- ``ia_i`` (kg m^2, or kg): armature, the rotor inertia reflected through the gear, added
  to ``M_ii`` (kind ``"armature"``, default 0; URDF has no element for it).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.chain.extract import SerialChain
from derive.planar.arm import Parameter

__all__ = ["SerialArm", "serial_arm", "GRAVITY"]

GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class SerialArm:
    """A :class:`~derive.chain.extract.SerialChain` with its SymPy symbols.

    Attributes
    ----------
    q, dq, ddq, tau : sympy.Matrix (n, 1)
        Joint positions (rad or m), rates, accelerations, efforts (N m or N).
    scale, viscous, coulomb, armature : tuple of sympy.Symbol (n,)
    mp, g : sympy.Symbol
    """

    chain: SerialChain
    q: sp.Matrix
    dq: sp.Matrix
    ddq: sp.Matrix
    tau: sp.Matrix
    scale: tuple
    mp: sp.Symbol
    g: sp.Symbol
    viscous: tuple
    coulomb: tuple
    armature: tuple

    @property
    def n(self) -> int:
        return self.chain.n

    @property
    def p(self) -> sp.Matrix:
        """``[s1..sn, mp, g, b1..bn, fc1..fcn, ia1..ian]`` (module docstring)."""
        return sp.Matrix([*self.scale, self.mp, self.g, *self.viscous, *self.coulomb,
                          *self.armature])

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """The entries of :attr:`p` with defaults, units and meaning, in order."""
        joints = self.chain.joints
        out = [Parameter(f"s{i}", 1.0, "1", f"mass scale of the body moved by joint "
                         f"{j.name!r} ({', '.join(j.links)}): mass and inertia, centre of "
                         "mass kept", "mass_scale") for i, j in enumerate(joints, 1)]
        out.append(Parameter("mp", 0.0, "kg", f"point payload at the origin of tip link "
                             f"{self.chain.tip!r}", "payload", allow_zero=True))
        out.append(Parameter("g", GRAVITY, "m/s^2", "gravitational acceleration along -z of "
                             "the world (root link) frame", "gravity"))
        out += [Parameter(f"b{i}", float(j.damping), "N s/m" if j.prismatic else "N m s/rad",
                          f"viscous friction of joint {j.name!r}", "viscous", allow_zero=True)
                for i, j in enumerate(joints, 1)]
        out += [Parameter(f"fc{i}", float(j.friction), "N" if j.prismatic else "N m",
                          f"Coulomb friction of joint {j.name!r}", "coulomb", allow_zero=True)
                for i, j in enumerate(joints, 1)]
        out += [Parameter(f"ia{i}", 0.0, "kg" if j.prismatic else "kg m^2",
                          f"armature (reflected rotor inertia) of joint {j.name!r}", "armature",
                          allow_zero=True)
                for i, j in enumerate(joints, 1)]
        return tuple(out)


def serial_arm(chain: SerialChain) -> SerialArm:
    """The symbols of ``chain`` (positions and rates real, parameters non-negative)."""
    idx = range(1, chain.n + 1)

    def column(name: str) -> sp.Matrix:
        return sp.Matrix([sp.Symbol(f"{name}{i}", real=True) for i in idx])

    def row(name: str) -> tuple:
        return tuple(sp.Symbol(f"{name}{i}", nonnegative=True) for i in idx)

    return SerialArm(chain=chain, q=column("q"), dq=column("dq"), ddq=column("ddq"),
                     tau=column("tau"), scale=row("s"), mp=sp.Symbol("mp", nonnegative=True),
                     g=sp.Symbol("g", nonnegative=True), viscous=row("b"), coulomb=row("fc"),
                     armature=row("ia"))

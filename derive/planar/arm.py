"""Symbols and parameters of a planar serial arm of uniform rods."""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = ["Parameter", "PlanarArm", "planar_arm", "DEFAULT_PARAMETERS", "Q1_ZEROS"]


@dataclass(frozen=True)
class Parameter:
    """One physical parameter: its symbol name, default value, unit and meaning.

    ``kind`` tells what the parameter is (``"mass"``, ``"length"``, ``"payload"``,
    ``"gravity"``), so that tools can perturb or scale it without knowing the model;
    ``allow_zero`` whether 0 is a valid value (every value must be finite and >= 0).
    """

    name: str
    default: float
    unit: str
    description: str
    kind: str
    allow_zero: bool = False


#: Defaults per number of links. n = 2 is the paper's Table 3 (m1 = 1 kg, m2 = 2 kg,
#: l1 = l2 = 0.5 m, g = 9.81 m/s^2). n = 3 appends a third 0.5 m, 0.5 kg rod (our
#: choice, documented in docs/derivation.md). ``mp`` is a point payload at the tip
#: of the last link, 0 kg in the paper's model.
DEFAULT_PARAMETERS: dict[int, dict[str, float]] = {
    1: {"m1": 1.0, "l1": 0.5},
    2: {"m1": 1.0, "m2": 2.0, "l1": 0.5, "l2": 0.5},
    3: {"m1": 1.0, "m2": 2.0, "m3": 0.5, "l1": 0.5, "l2": 0.5, "l3": 0.5},
}

#: Where ``q1 = 0`` points, and that direction's angle from the horizontal (rad):
#: ``horizontal`` is Appendix I as printed (G ~ cos q1); ``hanging`` measures q1 from the
#: downward vertical (x = 0 is the stable equilibrium), ``upright`` from the upward one.
Q1_ZEROS: dict[str, sp.Expr] = {"horizontal": sp.S.Zero, "hanging": -sp.pi / 2,
                                "upright": sp.pi / 2}


@dataclass(frozen=True)
class PlanarArm:
    """A planar serial arm of ``n`` uniform rods with relative joint angles.

    Link 1 is measured from the direction ``q1_zero`` (the horizontal unless told,
    see :data:`Q1_ZEROS`), link ``i > 1`` from link ``i - 1``; gravity acts along -y. Rod ``i`` has mass ``m_i``, length ``l_i``, centre of
    mass at ``l_i / 2`` and inertia ``m_i l_i^2 / 12`` about it. A point payload
    ``mp`` sits at the tip of the last rod.

    Attributes
    ----------
    q, dq, ddq, tau : sympy.Matrix, shape (n, 1)
        Joint angles (rad), rates (rad/s), accelerations (rad/s^2), torques (N m).
    m, l : tuple of sympy.Symbol
        Link masses (kg) and lengths (m).
    mp, g : sympy.Symbol
        Tip payload (kg) and gravitational acceleration (m/s^2).
    q1_zero : {"horizontal", "hanging", "upright"}
        Where ``q1 = 0`` points.
    """

    n: int
    q: sp.Matrix
    dq: sp.Matrix
    ddq: sp.Matrix
    tau: sp.Matrix
    m: tuple
    l: tuple
    mp: sp.Symbol
    g: sp.Symbol
    q1_zero: str = "horizontal"

    @property
    def q1_offset(self) -> sp.Expr:
        """Angle (rad) of the direction ``q1 = 0`` from the horizontal."""
        return Q1_ZEROS[self.q1_zero]

    @property
    def p(self) -> sp.Matrix:
        """Parameter vector ``p = [m1..mn, l1..ln, mp, g]`` (kg, m, kg, m/s^2)."""
        return sp.Matrix([*self.m, *self.l, self.mp, self.g])

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """The entries of :attr:`p` with defaults, units and meaning, in order."""
        defaults = DEFAULT_PARAMETERS[self.n]
        out = [Parameter(f"m{i}", defaults[f"m{i}"], "kg", f"mass of link {i}", "mass")
               for i in range(1, self.n + 1)]
        out += [Parameter(f"l{i}", defaults[f"l{i}"], "m", f"length of link {i}", "length")
                for i in range(1, self.n + 1)]
        out.append(Parameter("mp", 0.0, "kg", "point payload at the tip of the last link",
                             "payload", allow_zero=True))
        out.append(Parameter("g", 9.81, "m/s^2", "gravitational acceleration along -y",
                             "gravity", allow_zero=True))
        return tuple(out)


def planar_arm(n: int, q1_zero: str = "horizontal") -> PlanarArm:
    """Create the symbols of an ``n``-link planar arm (``n`` in 1..3), ``q1`` measured
    from ``q1_zero`` (a key of :data:`Q1_ZEROS`)."""
    if n not in DEFAULT_PARAMETERS:
        raise ValueError(f"links must be one of {sorted(DEFAULT_PARAMETERS)}, got {n!r}")
    if q1_zero not in Q1_ZEROS:
        raise ValueError(f"q1_zero must be one of {list(Q1_ZEROS)}, got {q1_zero!r}")
    idx = range(1, n + 1)
    real = {"real": True}
    positive = {"positive": True}
    return PlanarArm(
        n=n,
        q=sp.Matrix([sp.Symbol(f"q{i}", **real) for i in idx]),
        dq=sp.Matrix([sp.Symbol(f"dq{i}", **real) for i in idx]),
        ddq=sp.Matrix([sp.Symbol(f"ddq{i}", **real) for i in idx]),
        tau=sp.Matrix([sp.Symbol(f"tau{i}", **real) for i in idx]),
        m=tuple(sp.Symbol(f"m{i}", **positive) for i in idx),
        l=tuple(sp.Symbol(f"l{i}", **positive) for i in idx),
        mp=sp.Symbol("mp", nonnegative=True),
        g=sp.Symbol("g", nonnegative=True),
        q1_zero=q1_zero,
    )

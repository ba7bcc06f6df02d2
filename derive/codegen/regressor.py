"""The regressor ``Y(q, dq, ddq, p)`` and the nominal standard parameters ``pi(p)`` as CasADi
Functions (URDF chains: :mod:`derive.chain.regressor` derives them; planar arms:
:mod:`derive.planar.regressor`).

=========  ===============  ==========================================================
function   inputs           outputs
=========  ===============  ==========================================================
Y          q, dq, ddq, p    Y (n, 13 n): ``tau = Y pi``
pi         p                pi (13 n, 1): the standard parameters of the model at ``p``
=========  ===============  ==========================================================

For a chain ``Y`` is the Jacobian of the Newton-Euler ``tau`` in ``pi``, which is exact
because ``tau`` is linear in ``pi``; of ``p`` only ``g`` enters. For a planar arm ``Y`` is
derived column by column from the Lagrangian and holds the rods' lengths and ``g`` of
``p``. Either way ``Y(q, dq, ddq, p) pi(p)`` is the model's inverse dynamics
``M ddq + V + G + F``.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from derive.chain.arm import SerialArm
from derive.chain.regressor import (
    Regression,
    standard_parameter_names,
    standard_parameter_units,
)
from derive.codegen.to_casadi import SympyToCasadi
from derive.planar.arm import PlanarArm
from derive.planar.regressor import PlanarRegression

__all__ = ["build_regressor_functions", "build_planar_regressor_functions",
           "regressor_fields"]


def build_regressor_functions(arm: SerialArm, reg: Regression) -> dict[str, ca.Function]:
    """``Y`` and ``pi`` of the module docstring."""
    n = arm.n
    q, dq, a = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    p, pi = ca.SX.sym("p", len(arm.p)), ca.SX.sym("pi", reg.pi.shape[0])
    symbols = {}
    for i in range(n):
        symbols.update({arm.q[i]: q[i], arm.dq[i]: dq[i], arm.ddq[i]: a[i]})
    symbols.update({arm.p[i]: p[i] for i in range(len(arm.p))})
    symbols.update({reg.pi[i]: pi[i] for i in range(reg.pi.shape[0])})
    to_sx = SympyToCasadi(symbols)
    for symbol, expr in reg.tape.assignments:
        to_sx.bind(symbol, to_sx(expr))
    Y = ca.jacobian(to_sx(reg.tau), pi)
    return {
        "Y": ca.Function("Y", [q, dq, a, p], [ca.cse(ca.densify(Y))], ["q", "dq", "ddq", "p"],
                         ["Y"]),
        "pi": ca.Function("pi", [p], [ca.cse(to_sx(reg.nominal))], ["p"], ["pi"]),
    }


def build_planar_regressor_functions(arm: PlanarArm, reg: PlanarRegression
                                     ) -> dict[str, ca.Function]:
    """``Y`` and ``pi`` of the module docstring for a planar arm."""
    n = arm.n
    q, dq, a = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    p = ca.SX.sym("p", len(arm.p))
    symbols = {}
    for i in range(n):
        symbols.update({arm.q[i]: q[i], arm.dq[i]: dq[i], arm.ddq[i]: a[i]})
    symbols.update({arm.p[i]: p[i] for i in range(len(arm.p))})
    to_sx = SympyToCasadi(symbols)
    return {
        "Y": ca.Function("Y", [q, dq, a, p], [ca.cse(ca.densify(to_sx(reg.Y)))],
                         ["q", "dq", "ddq", "p"], ["Y"]),
        "pi": ca.Function("pi", [p], [ca.cse(ca.densify(to_sx(reg.nominal)))], ["p"], ["pi"]),
    }


def regressor_fields(arm: SerialArm | PlanarArm, functions: dict, p_default) -> dict:
    """The manifest's ``regressor`` entry: the order, units and nominal value of ``pi``."""
    prismatic = ([j.prismatic for j in arm.chain.joints] if isinstance(arm, SerialArm)
                 else [False] * arm.n)
    names = standard_parameter_names(arm.n)
    units = standard_parameter_units(prismatic)
    nominal = np.asarray(functions["pi"](p_default)).ravel()
    return {"regressor": {
        "function": "Y", "nominal_function": "pi",
        "description": "tau = Y(q, dq, ddq, p) pi; per body m, m c, and the inertia about the "
                       "joint frame's origin, in the joint frame (Pinocchio's order), then per "
                       "joint viscous friction, Coulomb friction, armature",
        "parameters": [{"name": name, "unit": unit, "nominal": float(value)}
                       for name, unit, value in zip(names, units, nominal)],
    }}

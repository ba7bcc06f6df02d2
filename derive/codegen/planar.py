"""Turn the symbolic model of a planar arm (:mod:`derive.planar`) into CasADi Functions,
C source and a manifest.

Every function takes the parameter vector ``p = [m1..mn, l1..ln, mp, g]`` as
its last input; the manifest records its names, units and defaults.

=========  ==================  ==========================================
function   inputs              outputs
=========  ==================  ==========================================
M          q, p                M (n, n), inertia matrix, kg m^2
C          q, dq, p            C (n, n), Coriolis matrix, V = C dq
V          q, dq, p            V (n, 1), Coriolis/centripetal torque, N m
G          q, p                G (n, 1), gravity torque, N m
f          x, u, p             xdot (2n, 1) = [dq; M^-1 (u - V - G)]
A          x, u, p             A (2n, 2n) = df/dx
B          x, u, p             B (2n, n) = df/du
energy     x, p                T, P: kinetic and potential energy, J
points     q, p                P (3, n+1), world coordinates (m) of the
                               base joint, each elbow and the tip: the
                               polyline an animation draws
hand_AB    p                   A, B of Appendix II as printed (2 links only,
                               with l = l1: the paper's model has l1 = l2)
Y          q, dq, ddq, p       Y (n, 13 n), the regressor: tau = Y pi
pi         p                   pi (13 n, 1), the standard parameters at p
=========  ==================  ==========================================

with ``x = [q; dq]`` (rad, rad/s) and ``u = tau`` (N m). ``Y`` and ``pi`` are those of
:mod:`derive.codegen.regressor` (:mod:`derive.planar.regressor` derives them), in the
frames of the arm's URDF (:mod:`derive.planar.urdf`); the manifest's ``regressor`` lists
``pi``.
"""
from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

import casadi as ca

from derive.codegen.artifacts import MANIFEST_NAME, source_sha256, write_folder
from derive.codegen.chain import SOURCE_URDF
from derive.codegen.regressor import build_planar_regressor_functions, regressor_fields
from derive.codegen.to_casadi import SympyToCasadi
from derive.planar.arm import PlanarArm, planar_arm
from derive.planar.hand_linearisation import (
    hand_state_space,
    hand_symbols,
    printed_terms,
)
from derive.planar.jacobians import jacobian_terms
from derive.planar.kinematics import joint_points
from derive.planar.lagrange import derive_equations
from derive.planar.regressor import derive_planar_regression
from derive.planar.urdf import planar_urdf

__all__ = ["build_functions", "write_model", "source_sha256", "MANIFEST_NAME", "STAGES"]

#: What ``write_model``'s ``progress(stage)`` is called with, in order, as each stage starts.
STAGES = ("equations of motion", "Jacobians", "CasADi functions", "files")


def _silent(stage: str) -> None:
    pass


def build_functions(arm: PlanarArm, progress=_silent) -> dict[str, ca.Function]:
    """Derive ``arm`` and build the named CasADi Functions listed in the module docstring;
    ``progress(stage)`` is told each of the first three :data:`STAGES` as it starts."""
    progress(STAGES[0])
    eom = derive_equations(arm)
    progress(STAGES[1])
    terms = jacobian_terms(eom)
    progress(STAGES[2])
    n = arm.n
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    u = ca.SX.sym("u", n)
    p = ca.SX.sym("p", len(arm.p))
    symbols = {arm.q[i]: q[i] for i in range(n)}
    symbols.update({arm.dq[i]: dq[i] for i in range(n)})
    symbols.update({arm.tau[i]: u[i] for i in range(n)})
    symbols.update({arm.p[i]: p[i] for i in range(len(arm.p))})
    to_sx = SympyToCasadi(symbols)

    M, C, V, G = (to_sx(e) for e in (eom.M, eom.C, eom.V, eom.G))
    h = to_sx(terms.h)
    ddq = ca.solve(M, h)
    dM_ddq = ca.horzcat(*(ca.mtimes(to_sx(dMj), ddq) for dMj in terms.dM_dq))
    A_lower = ca.solve(M, ca.horzcat(to_sx(terms.dh_dq) - dM_ddq, to_sx(terms.dh_ddq)))
    A = ca.vertcat(ca.horzcat(ca.SX.zeros(n, n), ca.SX.eye(n)), A_lower)
    B = ca.vertcat(ca.SX.zeros(n, n), ca.solve(M, ca.SX.eye(n)))
    x = ca.vertcat(q, dq)
    xq = {arm.q[i]: x[i] for i in range(n)}
    xq.update({arm.dq[i]: x[n + i] for i in range(n)})
    xq.update({arm.p[i]: p[i] for i in range(len(arm.p))})
    energy_sx = SympyToCasadi(xq)

    functions = {
        "M": ca.Function("M", [q, p], [ca.cse(M)], ["q", "p"], ["M"]),
        "C": ca.Function("C", [q, dq, p], [ca.cse(C)], ["q", "dq", "p"], ["C"]),
        "V": ca.Function("V", [q, dq, p], [ca.cse(V)], ["q", "dq", "p"], ["V"]),
        "G": ca.Function("G", [q, p], [ca.cse(G)], ["q", "p"], ["G"]),
        "f": ca.Function("f", [x, u, p], [ca.cse(ca.substitute(ca.vertcat(dq, ddq), ca.vertcat(q, dq), x))],
                         ["x", "u", "p"], ["xdot"]),
        "A": ca.Function("A", [x, u, p], [ca.cse(ca.substitute(A, ca.vertcat(q, dq), x))],
                         ["x", "u", "p"], ["A"]),
        "B": ca.Function("B", [x, u, p], [ca.cse(ca.substitute(B, ca.vertcat(q, dq), x))],
                         ["x", "u", "p"], ["B"]),
        "energy": ca.Function("energy", [x, p], [energy_sx(eom.T), energy_sx(eom.P)],
                              ["x", "p"], ["T", "P"]),
        "points": ca.Function("points", [q, p], [ca.cse(to_sx(joint_points(arm)))], ["q", "p"], ["P"]),
    }
    if n == 2:
        functions["hand_AB"] = _hand_linearisation(arm, p)
    functions.update(build_planar_regressor_functions(arm, derive_planar_regression(arm)))
    return functions


@lru_cache(maxsize=None)
def _printed_state_space() -> tuple:
    """``(symbols, A, B)`` of Appendix II as printed, simplified once per process (every
    2-link arm has the same)."""
    s = hand_symbols()
    A, B = hand_state_space(s, printed_terms(s))
    return s, A.as_immutable(), B.as_immutable()


def _hand_linearisation(arm: PlanarArm, p: ca.SX) -> ca.Function:
    """Appendix II's printed A and B as a function of ``p`` (l := l1)."""
    s, A, B = _printed_state_space()
    index = {name: i for i, name in enumerate(str(v) for v in arm.p)}
    to_sx = SympyToCasadi({s.m1: p[index["m1"]], s.m2: p[index["m2"]], s.l: p[index["l1"]],
                           s.g: p[index["g"]]})
    return ca.Function("hand_AB", [p], [to_sx(A), to_sx(B)], ["p"], ["A", "B"])


_Q1_ZERO_TEXT = {"horizontal": "horizontal", "hanging": "hanging (downward) vertical",
                 "upright": "upright vertical"}


def write_model(n: int, out_dir: Path, q1_zero: str = "horizontal", progress=_silent) -> dict:
    """Derive the ``n``-link arm, ``q1`` measured from ``q1_zero`` (see
    :data:`derive.planar.arm.Q1_ZEROS`), and write it into ``out_dir`` atomically.

    Files are produced in a sibling temporary folder that replaces ``out_dir``
    only when complete (:func:`derive.codegen.artifacts.write_folder`), so a failed run never
    leaves a half-written model. ``progress(stage)`` is told each of :data:`STAGES` as it
    starts. Returns the manifest.
    """
    arm = planar_arm(n, q1_zero)
    functions = build_functions(arm, progress)
    progress(STAGES[3])
    defaults = [p.default for p in arm.parameters]
    urdf = planar_urdf(n, {p.name: p.default for p in arm.parameters}, name=f"planar{n}",
                       q1_zero=q1_zero).encode()
    return write_folder(Path(out_dir), functions, {
        **regressor_fields(arm, functions, defaults),
        # the arm as a URDF chain (the same frames as the regressor's parameters), that an
        # identified model is written into (sim.identification.model_folder)
        "source": {"urdf": SOURCE_URDF, "urdf_sha256": hashlib.sha256(urdf).hexdigest(),
                   "copy": SOURCE_URDF, "robot": f"planar{n}", "base": "base", "tip": "tip",
                   "locked_joints": [],
                   "joints": [{"name": f"joint{i}", "links": [f"link{i}"]}
                              for i in range(1, n + 1)]},
        "links": n,
        "description": f"planar {n}-link arm of uniform rods, relative angles, "
                       f"link 1 from the {_Q1_ZERO_TEXT[q1_zero]}, gravity along -y",
        "q1_zero": q1_zero,
        "state": [f"q{i}" for i in range(1, n + 1)] + [f"dq{i}" for i in range(1, n + 1)],
        "state_units": ["rad"] * n + ["rad/s"] * n,
        "input": [f"tau{i}" for i in range(1, n + 1)],
        "input_units": ["N m"] * n,
        "parameters": [{"name": p.name, "default": p.default, "unit": p.unit,
                        "description": p.description, "kind": p.kind,
                        "allow_zero": p.allow_zero} for p in arm.parameters],
    }, extra_files={SOURCE_URDF: urdf})

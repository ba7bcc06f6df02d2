"""CasADi Functions, C source and manifest of a serial chain read from a URDF.

Same folder layout and function names as the planar arms (:mod:`derive.codegen.planar`),
with ``p = [s1..sn, mp, g, b1..bn, fc1..fcn, ia1..ian]`` (:mod:`derive.chain.arm`), and
the regressor ``Y`` and nominal standard parameters ``pi`` (:mod:`derive.codegen.regressor`):

=========  ==========  =========================================================
function   inputs      outputs
=========  ==========  =========================================================
M          q, p        M (n, n), kg m^2 (kg for prismatic rows/columns)
C          q, dq, p    C (n, n), ``dM/dt - 2C`` skew, ``C dq = V``
V          q, dq, p    V (n, 1), Coriolis/centripetal effort
G          q, p        G (n, 1), gravity effort
friction   dq, p       F (n, 1) = b . dq + fc . sign(dq)
f          x, u, p     xdot (2n, 1) = [dq; M^-1 (u - V - G - F)]
A          x, u, p     A (2n, 2n) = df/dx
B          x, u, p     B (2n, n) = df/du
energy     x, p        T, P: kinetic and potential energy, J
points     q, p        P (3, n + 1): world coordinates (m) of each joint frame, then the tip
=========  ==========  =========================================================

``A`` and ``B`` are exact: with the Newton-Euler inverse dynamics
``ID(q, dq, a) = M a + V + G + F``, differentiating ``ID(q, dq, ddq(x, u)) = u`` gives

    d ddq / dx = -M^-1 dID/dx |_{a = ddq},     d ddq / du = M^-1,

and CasADi's algorithmic differentiation forms ``dID/dx`` on the SymPy-derived
graph (the same route as Pinocchio's ``computeABADerivatives``); ``M^-1`` stays a
linear solve, one LDL^T factorisation of M shared by f, A and B
(:mod:`derive.codegen.linear_solve`).
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import casadi as ca
import numpy as np

from armctl.base.bounded import MAX_URDF, read_bytes
from derive.chain.arm import SerialArm, serial_arm
from derive.chain.dynamics import SerialEquations, derive_serial
from derive.chain.extract import SerialChain, extract_chain
from derive.chain.regressor import derive_regression
from derive.chain.urdf import UrdfError, read_urdf
from derive.codegen.artifacts import check_output_folder, write_folder
from derive.codegen.forked import Forked
from derive.codegen.linear_solve import LDLT
from derive.codegen.regressor import build_regressor_functions, regressor_fields
from derive.codegen.to_casadi import SympyToCasadi

__all__ = ["build_serial_functions", "write_urdf_model", "manifest_fields", "SOURCE_URDF"]

#: The URDF the model was derived from, copied into its folder as it was read, so that the
#: folder alone can be derived again (``armctl identify`` writes an identified one).
SOURCE_URDF = "source.urdf"


def _translator(arm: SerialArm, eqs: SerialEquations, q, dq, a, p) -> SympyToCasadi:
    symbols = {}
    for i in range(arm.n):
        symbols.update({arm.q[i]: q[i], arm.dq[i]: dq[i], arm.ddq[i]: a[i]})
    symbols.update({arm.p[i]: p[i] for i in range(len(arm.p))})
    to_sx = SympyToCasadi(symbols)
    for symbol, expr in eqs.tape.assignments:
        to_sx.bind(symbol, to_sx(expr))
    return to_sx


def build_serial_functions(arm: SerialArm, eqs: SerialEquations) -> dict[str, ca.Function]:
    """The named CasADi Functions of the module docstring."""
    n = arm.n
    q, dq, a = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    u, p = ca.SX.sym("u", n), ca.SX.sym("p", len(arm.p))
    to_sx = _translator(arm, eqs, q, dq, a, p)
    M, C, V, G, F, h, ID, points = (to_sx(e) for e in (eqs.M, eqs.C, eqs.V, eqs.G, eqs.F,
                                                         eqs.h, eqs.ID, eqs.points))
    T, P = to_sx(eqs.T), to_sx(eqs.P)
    x = ca.vertcat(q, dq)
    factor = LDLT(M)
    ddq = factor.solve(u - h - F)
    dID_dx = ca.substitute(ca.jacobian(ID, x), a, ddq)
    A = ca.vertcat(ca.horzcat(ca.SX.zeros(n, n), ca.SX.eye(n)), -factor.solve(dID_dx))
    B = ca.vertcat(ca.SX.zeros(n, n), factor.solve(ca.SX.eye(n)))
    xs = ca.SX.sym("x", 2 * n)

    def of_x(expr):
        return ca.cse(ca.substitute(expr, x, xs))

    return {
        "M": ca.Function("M", [q, p], [ca.cse(M)], ["q", "p"], ["M"]),
        "C": ca.Function("C", [q, dq, p], [ca.cse(C)], ["q", "dq", "p"], ["C"]),
        "V": ca.Function("V", [q, dq, p], [ca.cse(V)], ["q", "dq", "p"], ["V"]),
        "G": ca.Function("G", [q, p], [ca.cse(G)], ["q", "p"], ["G"]),
        "friction": ca.Function("friction", [dq, p], [ca.cse(F)], ["dq", "p"], ["F"]),
        "f": ca.Function("f", [xs, u, p], [of_x(ca.vertcat(dq, ddq))], ["x", "u", "p"], ["xdot"]),
        "A": ca.Function("A", [xs, u, p], [of_x(A)], ["x", "u", "p"], ["A"]),
        "B": ca.Function("B", [xs, u, p], [of_x(B)], ["x", "u", "p"], ["B"]),
        "energy": ca.Function("energy", [xs, p], [of_x(T), of_x(P)], ["x", "p"], ["T", "P"]),
        "points": ca.Function("points", [q, p], [ca.cse(points)], ["q", "p"], ["P"]),
    }


#: Seeded joint positions (besides q = 0) at which M(q) must be positive definite.
_SPD_SAMPLES, _SPD_SEED = 16, 0


def _check_mass_matrix(chain: SerialChain, functions: dict, p_default: np.ndarray,
                       source: str) -> None:
    """Refuse a chain whose M(0) is singular (some joint moves no mass or inertia), or whose
    M(q) is not positive definite at q = 0 and at :data:`_SPD_SAMPLES` seeded q in [-pi, pi]
    (a semidefinite link inertia, such as a rod's, is fine as long as M stays definite)."""
    M = np.asarray(functions["M"](np.zeros(chain.n), p_default))
    for i, joint in enumerate(chain.joints):
        if not M[i, i] > 0:
            raise UrdfError(f"{source}: joint {joint.name!r} moves no mass or inertia "
                            f"(links {', '.join(joint.links)}); the mass matrix is singular")
    rng = np.random.default_rng(_SPD_SEED)
    for q in [np.zeros(chain.n), *rng.uniform(-np.pi, np.pi, (_SPD_SAMPLES, chain.n))]:
        M = np.asarray(functions["M"](q, p_default))
        smallest = np.linalg.eigvalsh(M).min()
        if not smallest > 0:
            where = "q = 0" if not q.any() else f"q = [{', '.join(f'{v:.3g}' for v in q)}]"
            raise UrdfError(f"{source}: the mass matrix at {where} is not positive definite "
                            f"(smallest eigenvalue {smallest:.3g})")


def _noted(notes, source: str, strict: bool) -> None:
    """Warn of each note (one line each), or, with ``strict``, refuse the first."""
    import warnings

    if strict and notes:
        raise UrdfError(f"{source}: {notes[0]} (--strict)"
                        + (f"; and {len(notes) - 1} more" if len(notes) > 1 else ""))
    for note in notes:
        warnings.warn(f"{source}: {note}", stacklevel=3)


def _limit(value):
    return None if value is None else float(value)


def manifest_fields(chain: SerialChain, arm: SerialArm, urdf_name: str, urdf_sha: str) -> dict:
    """Everything the manifest records beyond the functions and files."""
    n = chain.n
    position = ["m" if j.prismatic else "rad" for j in chain.joints]
    effort = ["N" if j.prismatic else "N m" for j in chain.joints]
    return {
        "links": n,
        "description": f"serial chain of {n} joints of URDF robot {chain.robot!r}, from link "
                       f"{chain.base!r} to {chain.tip!r}; q = URDF joint positions; gravity "
                       "along -z of the root link frame",
        "source": {"urdf": urdf_name, "urdf_sha256": urdf_sha, "copy": SOURCE_URDF,
                   "robot": chain.robot,
                   "base": chain.base, "tip": chain.tip, "locked_joints": list(chain.locked)},
        "joint_names": [j.name for j in chain.joints],
        "joints": [{"name": j.name, "type": j.type, "links": list(j.links),
                    "unit": position[i], "rate_unit": f"{position[i]}/s", "effort_unit": effort[i],
                    "limit": {"effort": _limit(j.limit.effort), "velocity": _limit(j.limit.velocity),
                              "lower": _limit(j.limit.lower), "upper": _limit(j.limit.upper)}}
                   for i, j in enumerate(chain.joints)],
        "state": [f"q{i}" for i in range(1, n + 1)] + [f"dq{i}" for i in range(1, n + 1)],
        "state_units": position + [f"{u}/s" for u in position],
        "input": [f"tau{i}" for i in range(1, n + 1)],
        "input_units": effort,
        "parameters": [{"name": p.name, "default": p.default, "unit": p.unit,
                        "description": p.description, "kind": p.kind,
                        "allow_zero": p.allow_zero} for p in arm.parameters],
        "points": "world coordinates (m) of each joint frame's origin, base to tip (a "
                  "prismatic joint's after its travel), then the tip link's origin; shape "
                  "(3, n + 1)",
    }


def _regressor_functions(arm: SerialArm) -> dict[str, ca.Function]:
    return build_regressor_functions(arm, derive_regression(arm))


def write_urdf_model(urdf: Path, out_dir: Path, base: str | None = None,
                     tip: str | None = None, name: str | None = None, strict: bool = False,
                     force: bool = False, jobs: int = 1) -> dict:
    """Derive the chain ``base -> tip`` of ``urdf`` and write it into ``out_dir`` atomically,
    as the model ``name`` (default the folder's name).

    What the URDF reading notes (unknown elements or attributes, a moving joint without
    ``<limit>``, a moving link without ``<inertial>``, each with its line) is warned of, one
    ``warnings.warn`` each; ``strict`` refuses it instead. ``force`` accepts masses,
    inertias, lengths and axes beyond :data:`derive.chain.physical.RANGES`. With ``jobs``
    of 2 or more the regressor ``Y, pi`` is built in a forked process at the same time as
    the other functions (:mod:`derive.codegen.forked`; the same files).

    Raises :class:`~derive.chain.urdf.UrdfError` or
    :class:`~derive.codegen.artifacts.OutputFolderError` before writing anything.
    """
    check_output_folder(out_dir)
    robot = read_urdf(urdf, force=force)
    chain = extract_chain(robot, base=base, tip=tip)
    _noted([*robot.notes, *chain.notes], robot.source, strict)
    arm = serial_arm(chain)
    if jobs >= 2:
        with Forked(_regressor_functions, arm, what="regressor") as regressor:
            functions = build_serial_functions(arm, derive_serial(arm))
            functions.update(regressor.result())
    else:
        functions = build_serial_functions(arm, derive_serial(arm))
        functions.update(_regressor_functions(arm))
    defaults = np.array([par.default for par in arm.parameters])
    _check_mass_matrix(chain, functions, defaults, robot.source)
    source = read_bytes(Path(urdf), MAX_URDF)
    sha = hashlib.sha256(source).hexdigest()
    fields = {**manifest_fields(chain, arm, Path(urdf).name, sha),
              **regressor_fields(arm, functions, defaults)}
    return write_folder(out_dir, functions, fields, name=name,
                        extra_files={SOURCE_URDF: source})

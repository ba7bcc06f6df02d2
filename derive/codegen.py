"""Turn the symbolic model into CasADi Functions, C source and a manifest.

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
hand_AB    p                   A, B of Appendix II as printed (2 links only,
                               with l = l1: the paper's model has l1 = l2)
=========  ==================  ==========================================

with ``x = [q; dq]`` (rad, rad/s) and ``u = tau`` (N m).
"""
from __future__ import annotations

import hashlib
import json
import platform
import shutil
from pathlib import Path

import casadi as ca
import sympy as sp

from derive.arm import PlanarArm, planar_arm
from derive.hand_linearisation import hand_state_space, hand_symbols, printed_terms
from derive.jacobians import jacobian_terms
from derive.lagrange import derive_equations
from derive.to_casadi import SympyToCasadi

__all__ = ["build_functions", "write_model", "source_sha256", "MANIFEST_NAME"]

MANIFEST_NAME = "manifest.json"
DERIVE_DIR = Path(__file__).resolve().parent


def source_sha256(root: Path = DERIVE_DIR) -> str:
    """SHA-256 over the derivation sources (``derive/*.py``, names and bytes, sorted)."""
    digest = hashlib.sha256()
    for path in sorted(root.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def build_functions(arm: PlanarArm) -> dict[str, ca.Function]:
    """Derive ``arm`` and build the named CasADi Functions listed in the module docstring."""
    eom = derive_equations(arm)
    terms = jacobian_terms(eom)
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
    }
    if n == 2:
        functions["hand_AB"] = _hand_linearisation(arm, p)
    return functions


def _hand_linearisation(arm: PlanarArm, p: ca.SX) -> ca.Function:
    """Appendix II's printed A and B as a function of ``p`` (l := l1)."""
    s = hand_symbols()
    A, B = hand_state_space(s, printed_terms(s))
    index = {name: i for i, name in enumerate(str(v) for v in arm.p)}
    to_sx = SympyToCasadi({s.m1: p[index["m1"]], s.m2: p[index["m2"]], s.l: p[index["l1"]],
                           s.g: p[index["g"]]})
    return ca.Function("hand_AB", [p], [to_sx(A), to_sx(B)], ["p"], ["A", "B"])


_Q1_ZERO_TEXT = {"horizontal": "horizontal", "hanging": "hanging (downward) vertical",
                 "upright": "upright vertical"}


def _signature(fun: ca.Function) -> dict:
    def ports(count, name, sparsity):
        return [{"name": name(i), "shape": list(sparsity(i).shape)} for i in range(count)]
    return {
        "inputs": ports(fun.n_in(), fun.name_in, fun.sparsity_in),
        "outputs": ports(fun.n_out(), fun.name_out, fun.sparsity_out),
        "instructions": int(fun.n_instructions()),
    }


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_model(n: int, out_dir: Path, q1_zero: str = "horizontal") -> dict:
    """Derive the ``n``-link arm, ``q1`` measured from ``q1_zero`` (see
    :data:`derive.arm.Q1_ZEROS`), and write it into ``out_dir`` atomically.

    Files are produced in a sibling temporary folder that replaces ``out_dir``
    only when complete, so a failed run never leaves a half-written model.
    Returns the manifest.
    """
    arm = planar_arm(n, q1_zero)
    functions = build_functions(arm)
    out_dir = Path(out_dir)
    name = out_dir.name
    tmp = out_dir.with_name(out_dir.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)

    files = {}
    for key, fun in functions.items():
        fun.save(str(tmp / f"{key}.casadi"))
        files[f"{key}.casadi"] = _sha256(tmp / f"{key}.casadi")
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for fun in functions.values():
        gen.add(fun)
    gen.generate(str(tmp) + "/")
    files[f"{name}.c"] = _sha256(tmp / f"{name}.c")

    manifest = {
        "model": name,
        "links": n,
        "description": f"planar {n}-link arm of uniform rods, relative angles, "
                       f"link 1 from the {_Q1_ZERO_TEXT[q1_zero]}, gravity along -y",
        "q1_zero": q1_zero,
        "source_sha256": source_sha256(),
        "tools": {"python": ".".join(platform.python_version_tuple()[:2]), "sympy": sp.__version__,
                  "casadi": ca.__version__},
        "state": [f"q{i}" for i in range(1, n + 1)] + [f"dq{i}" for i in range(1, n + 1)],
        "state_units": ["rad"] * n + ["rad/s"] * n,
        "input": [f"tau{i}" for i in range(1, n + 1)],
        "input_units": ["N m"] * n,
        "parameters": [{"name": p.name, "default": p.default, "unit": p.unit,
                        "description": p.description, "kind": p.kind,
                        "allow_zero": p.allow_zero} for p in arm.parameters],
        "functions": {key: {"file": f"{key}.casadi", **_signature(fun)}
                      for key, fun in functions.items()},
        "c_source": f"{name}.c",
        "files": files,
    }
    (tmp / MANIFEST_NAME).write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    if out_dir.exists():
        shutil.rmtree(out_dir)
    tmp.rename(out_dir)
    return manifest

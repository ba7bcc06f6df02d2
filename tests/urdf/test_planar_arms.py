"""One path serves every arm: the planar arms through the URDF route equal the
Euler-Lagrange derivation (generated/arm2, arm3), numerically and symbolically."""
import numpy as np
import pytest
import sympy as sp

from derive.chain.arm import serial_arm
from derive.chain.dynamics import derive_serial
from derive.chain.extract import ChainJoint, SerialChain
from derive.chain.frames import Inertial, Transform
from derive.chain.urdf import Limit
from derive.planar.arm import planar_arm
from derive.planar.lagrange import derive_equations
from derive.planar.urdf import planar_urdf
from sim.core.model import load_model
from tests.urdf.conftest import MODELS, relative_error

PAIRS = [("paper_arm2", "arm2"), ("planar3", "arm3")]


def test_shipped_paper_arm_is_the_generator_output():
    assert (MODELS / "paper_arm2.urdf").read_text() == planar_urdf(2)


def _planar_parameters(planar, urdf_model, rng):
    """Random rod masses and payload for ``planar``, and the same plant as URDF parameters
    (mass scale = mass / URDF mass)."""
    n = planar.n
    scales = rng.uniform(0.5, 1.5, n)
    payload = rng.uniform(0.0, 1.0)
    p = planar.p.copy()
    p[:n] *= scales
    p[2 * n] = payload
    return planar.with_parameters(p), urdf_model.with_parameters(
        {**{f"s{i + 1}": s for i, s in enumerate(scales)}, "mp": payload})


@pytest.mark.parametrize("urdf_name, planar_name", PAIRS)
def test_urdf_route_equals_euler_lagrange(urdf_models, urdf_name, planar_name):
    """M, V, G <= 1e-12 relative at 1,000 seeded states (default and perturbed plants);
    f, A, B <= 1e-11: the CasADi derivative of the Newton-Euler graph equals SymPy's
    own partials, from which generated/arm<n>'s A is assembled."""
    planar, urdf = load_model(planar_name), load_model(urdf_models / urdf_name)
    rng = np.random.default_rng(3)
    errors = {k: 0.0 for k in ("M", "V", "G", "f", "A", "B", "E")}
    for k in range(1000):
        a, b = (planar, urdf) if k % 2 == 0 else _planar_parameters(planar, urdf, rng)
        n = a.n
        q, dq, u = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n), rng.uniform(-20, 20, n)
        x = np.concatenate([q, dq])
        pairs = {"M": (b.M(q), a.M(q)), "V": (b.V(q, dq), a.V(q, dq)), "G": (b.G(q), a.G(q)),
                 "f": (b.f(x, u), a.f(x, u)), "A": (b.A(x, u), a.A(x, u)),
                 "B": (b.B(x, u), a.B(x, u)), "E": (b.energy(x), a.energy(x))}
        for key, (ours, ref) in pairs.items():
            errors[key] = max(errors[key], relative_error(ours, ref))
    assert max(errors[k] for k in "MVG") <= 1e-12, errors
    assert max(errors[k] for k in "fABE") <= 1e-11, errors


def _symbolic_chain(arm) -> SerialChain:
    """The planar arm of :mod:`derive.planar.urdf` with SymPy masses and lengths."""
    joints = []
    for i in range(arm.n):
        m, l = arm.m[i], arm.l[i]
        offset = arm.l[i - 1] if i else 0
        rod = m * l**2 / 12
        joints.append(ChainJoint(
            name=f"joint{i + 1}", type="continuous",
            origin=Transform(np.eye(3), np.array([offset, 0, 0], dtype=object)),
            axis=np.array([0.0, -1.0, 0.0]),
            body=Inertial(m, np.array([l / 2, 0, 0], dtype=object),
                          np.array([[sp.Symbol(f"ixx{i + 1}"), 0, 0], [0, rod, 0], [0, 0, rod]],
                                   dtype=object)),
            links=(f"link{i + 1}",), limit=Limit(), damping=0.0, friction=0.0))
    tip = Transform(np.eye(3), np.array([arm.l[-1], 0, 0], dtype=object))
    return SerialChain(robot="planar", base="base", tip="tip", joints=tuple(joints),
                       tip_frame=tip, locked=())


@pytest.mark.parametrize("n", [2, 3])
def test_newton_euler_equals_euler_lagrange_symbolically(n):
    """With symbolic masses and lengths: the Jacobian M is derive.planar.lagrange's Hessian of T,
    Newton-Euler's V and G are its Christoffel V and dP/dq, and the closed-form C is
    the Christoffel C (for these arms), all exactly (simplify(difference) == 0)."""
    planar = planar_arm(n)
    eom = derive_equations(planar)
    arm = serial_arm(_symbolic_chain(planar))
    eqs = derive_serial(arm)
    rename = {**{arm.q[i]: planar.q[i] for i in range(n)},
              **{arm.dq[i]: planar.dq[i] for i in range(n)},
              **{s: 1 for s in arm.scale}, **{ia: 0 for ia in arm.armature},
              arm.mp: planar.mp, arm.g: planar.g}
    for ours, theirs in ((eqs.M, eom.M), (eqs.V, eom.V), (eqs.G, eom.G), (eqs.C, eom.C)):
        difference = eqs.tape.expand(ours).xreplace(rename) - theirs
        assert all(_vanishes(e, planar.q) for e in difference)


def _vanishes(expr, q) -> bool:
    """Whether a trigonometric polynomial in ``q`` is identically 0: expand the sums of
    angles, write ``c_i = cos q_i``, ``s_i = sin q_i`` and reduce modulo ``s_i^2 + c_i^2 - 1``
    (a Groebner basis, so the remainder is 0 exactly when the expression is)."""
    c = [sp.Dummy(f"c{i}") for i in range(len(q))]
    s = [sp.Dummy(f"s{i}") for i in range(len(q))]
    trig = {**{sp.cos(qi): ci for qi, ci in zip(q, c)}, **{sp.sin(qi): si for qi, si in zip(q, s)}}
    poly = sp.expand(sp.expand_trig(expr)).xreplace(trig)
    if poly == 0:
        return True
    gens = sorted(poly.free_symbols | set(c) | set(s), key=sp.default_sort_key)
    _, remainder = sp.reduced(poly, [si**2 + ci**2 - 1 for ci, si in zip(c, s)], *gens)
    return remainder == 0

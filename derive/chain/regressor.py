"""The inverse dynamics of a serial chain as a linear function of its standard parameters.

With per moving body ``i`` its mass ``m_i``, first moment ``h_i = m_i c_i`` and inertia
``J_i`` about the joint frame's origin, both in the joint frame (the URDF child link's
frame, Pinocchio's local frame), and per joint viscous friction ``b_i``, Coulomb friction
``fc_i`` and armature ``ia_i``,

    pi = [m_1, h_1x, h_1y, h_1z, J_1xx, J_1xy, J_1yy, J_1xz, J_1yz, J_1zz, ..., (body n),
          b_1..b_n, fc_1..fc_n, ia_1..ia_n]          (13 n entries; Pinocchio's body order)

and ``tau = Y(q, dq, ddq) pi``. Newton-Euler in the world frame with ``h = R h_loc`` and
``J = R J_loc R^T`` gives, for the acceleration ``a_i`` of the body's origin (gravity as
an upward acceleration of the base),

    F_i = m_i a_i + al_i x h_i + w_i x (w_i x h_i),
    N_i = J_i al_i + w_i x (J_i w_i) + h_i x a_i           (moment about the origin p_i),

both linear in the body's 10 parameters; the backward pass sums them as in
:mod:`derive.chain.newton_euler`, and ``tau_i = z_i . n_i`` (or ``z_i . f_i``) plus
``b_i dq_i + fc_i sign(dq_i) + ia_i ddq_i``. ``J = J_c + m (|c|^2 1 - c c^T)`` relates
``J`` to the inertia about the centre of mass (the parallel-axis theorem).

The nominal ``pi(p)`` of a model's runtime parameters ``p`` (mass scales, tip payload,
friction, armature; :mod:`derive.chain.arm`) is linear in ``p``: body ``i`` scaled by
``s_i``, the payload ``mp`` a point mass at the tip frame's origin added to the last body.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from derive.chain.arm import SerialArm
from derive.chain.kinematics import Kinematics, forward_kinematics
from derive.chain.tape import (
    ZERO3,
    Tape,
    add,
    const,
    cross,
    dot,
    matmul,
    matvec,
    scale,
    sub,
)

__all__ = ["BODY_PARAMETERS", "Regression", "derive_regression", "standard_parameter_names",
           "standard_parameter_units"]

#: The 10 inertial parameters of a body, in Pinocchio's order (``m c`` and ``J`` about the
#: joint frame's origin, in that frame).
BODY_PARAMETERS = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


def standard_parameter_names(n: int) -> list[str]:
    """``["m_1", "mcx_1", ..., "Izz_n", "b_1".."b_n", "fc_1".."fc_n", "ia_1".."ia_n"]``."""
    body = [f"{name}_{i}" for i in range(1, n + 1) for name in BODY_PARAMETERS]
    return body + [f"{kind}_{i}" for kind in ("b", "fc", "ia") for i in range(1, n + 1)]


def standard_parameter_units(prismatic) -> list[str]:
    """The unit of each entry of :func:`standard_parameter_names` (``prismatic`` per joint)."""
    body = ["kg", "kg m", "kg m", "kg m"] + ["kg m^2"] * 6
    units = body * len(prismatic)
    units += ["N s/m" if p else "N m s/rad" for p in prismatic]
    units += ["N" if p else "N m" for p in prismatic]
    units += ["kg" if p else "kg m^2" for p in prismatic]
    return units


@dataclass(frozen=True)
class Regression:
    """``tau = Y pi`` of a chain: ``tau`` in the inputs and ``pi`` (symbols), and ``pi(p)``.

    Attributes
    ----------
    pi : sympy.Matrix (13 n, 1)
        Symbols of the standard parameters (module docstring order).
    tau : sympy.Matrix (n, 1)
        Inverse dynamics, linear in ``pi``; in ``q, dq, ddq``, ``g`` and the ``tape``'s names.
    nominal : sympy.Matrix (13 n, 1)
        ``pi`` of the runtime parameters ``p`` of the arm (linear in ``p``).
    """

    arm: SerialArm
    tape: Tape
    pi: sp.Matrix
    tau: sp.Matrix
    nominal: sp.Matrix


def _symmetric(xx, xy, yy, xz, yz, zz) -> tuple:
    return ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))


def _nominal(arm: SerialArm) -> sp.Matrix:
    """``pi(p)``: each body's URDF inertial scaled by ``s_i``, the payload on the last body."""
    out = []
    last = arm.n - 1
    for i, joint in enumerate(arm.chain.joints):
        body = joint.body
        c = np.asarray(body.com, dtype=float)
        J = np.asarray(body.I, dtype=float) + body.mass * (c @ c * np.eye(3) - np.outer(c, c))
        values = [body.mass, *(body.mass * c), J[0, 0], J[0, 1], J[1, 1], J[0, 2], J[1, 2],
                  J[2, 2]]
        entries = [arm.scale[i] * const(v) for v in values]
        if i == last:
            t = np.asarray(arm.chain.tip_frame.p, dtype=float)
            Jt = t @ t * np.eye(3) - np.outer(t, t)
            point = [1.0, *t, Jt[0, 0], Jt[0, 1], Jt[1, 1], Jt[0, 2], Jt[1, 2], Jt[2, 2]]
            entries = [e + arm.mp * const(v) for e, v in zip(entries, point)]
        out += entries
    return sp.Matrix(out + list(arm.viscous) + list(arm.coulomb) + list(arm.armature))


def _forces(kin: Kinematics, arm: SerialArm, params) -> sp.Matrix:
    """Newton-Euler of the module docstring with body parameters ``params`` (n lists of 10)."""
    tape = kin.tape
    w, al, a, p_prev = ZERO3, ZERO3, (sp.S.Zero, sp.S.Zero, arm.g), ZERO3
    forces, moments = [], []
    for i, body in enumerate(kin.bodies):
        d = sub(body.p, p_prev)
        a = add(a, cross(al, d), cross(w, cross(w, d)))
        if body.prismatic:
            a = add(a, scale(arm.ddq[i], body.z), scale(2 * arm.dq[i], cross(w, body.z)))
        else:
            al = tape.vec(add(al, scale(arm.ddq[i], body.z), scale(arm.dq[i], cross(w, body.z))))
            w = tape.vec(add(w, scale(arm.dq[i], body.z)))
        a = tape.vec(a)
        m, hx, hy, hz, *J_loc = params[i]
        h = tape.vec(matvec(body.R, (hx, hy, hz)))
        RJ = matmul(body.R, _symmetric(*J_loc))
        J = tape.mat(matmul(RJ, tuple(zip(*body.R))))
        F = add(scale(m, a), cross(al, h), cross(w, cross(w, h)))
        N = add(matvec(J, al), cross(w, tape.vec(matvec(J, w))), cross(h, a))
        forces.append(tape.vec(F))
        moments.append(tape.vec(N))
        p_prev = body.p
    f, n = ZERO3, ZERO3
    tau = [None] * arm.n
    for i in reversed(range(arm.n)):
        body = kin.bodies[i]
        if i + 1 < arm.n:
            n = add(n, cross(sub(kin.bodies[i + 1].p, body.p), f))
        f = tape.vec(add(forces[i], f))
        n = tape.vec(add(moments[i], n))
        tau[i] = tape.let(dot(body.z, f if body.prismatic else n))
    return sp.Matrix(tau)


def derive_regression(arm: SerialArm) -> Regression:
    """``tau(q, dq, ddq, pi)`` and ``pi(p)`` of ``arm`` (module docstring)."""
    n = arm.n
    names = standard_parameter_names(n)
    pi = sp.Matrix([sp.Symbol(f"pi_{name}", real=True) for name in names])
    params = [list(pi[10 * i: 10 * i + 10]) for i in range(n)]
    b, fc, ia = pi[10 * n: 11 * n], pi[11 * n: 12 * n], pi[12 * n:]
    tape = Tape(prefix="y")
    kin = forward_kinematics(arm, tape)
    tau = _forces(kin, arm, params)
    tau += sp.Matrix([b[i] * arm.dq[i] + fc[i] * sp.sign(arm.dq[i]) + ia[i] * arm.ddq[i]
                      for i in range(n)])
    return Regression(arm=arm, tape=tape, pi=pi, tau=tau, nominal=_nominal(arm))

"""Equations of motion of a serial chain: Euler-Lagrange M and C, Newton-Euler V and G.

The kinetic energy of body ``i`` (mass ``s_i m_i``, world inertia ``s_i I_i`` about its
centre of mass, COM Jacobian ``Jv_i``, angular Jacobian ``Jw_i``) and of the payload
``mp`` at the tip is

    T = 1/2 dq^T M(q) dq,   M = sum_i s_i (m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i) + mp Jt^T Jt,

so M is the Hessian of T in ``dq``, as Euler-Lagrange defines it; the armature ``ia`` of
each joint adds ``diag(ia)`` to M and ``1/2 sum ia_i dq_i^2`` to T (a rotor spinning with
its joint, its own gyroscopic terms neglected, as Pinocchio's ``armature`` does).
Differentiating ``T`` along the motion gives a Coriolis matrix in closed form, without any symbolic
derivative of M:

    C = sum_i s_i (m_i Jv_i^T dJv_i + Jw_i^T I_i dJw_i + Jw_i^T [w_i]x I_i Jw_i) + mp Jt^T dJt.

Its ``C dq`` is the generalised inertia force at ``ddq = 0`` (Kane's form of the
Lagrange equations) and ``dM/dt - 2C`` is skew: the body terms give
``dJ^T A J - J^T A dJ`` and ``-Jw^T ([w]x I + I [w]x) Jw``, both skew for symmetric
``A`` and ``I``. V and G come from recursive Newton-Euler (:mod:`derive.chain.newton_euler`),
``V = ID(q, dq, 0)|_{g=0}``, ``G = ID(q, 0, 0)``, which grows linearly in n; the
potential energy is ``P = g (sum_i s_i m_i z_ci + mp z_tip)``. Friction is

    F(dq) = b . dq + fc . sign(dq),   sign(0) = 0,

and the motion ``M ddq + V + G + F = tau``.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.chain.arm import SerialArm
from derive.chain.kinematics import (
    Kinematics,
    forward_kinematics,
    point_jacobian,
    velocities,
)
from derive.chain.newton_euler import inverse_dynamics
from derive.chain.tape import ZERO3, Tape, add, cross, dot, matvec, sub

__all__ = ["SerialEquations", "derive_serial"]


@dataclass(frozen=True)
class SerialEquations:
    """``M ddq + V + G + F = tau`` of a serial chain; every expression is in the inputs
    (``q, dq, ddq, p``) and the symbols named on ``tape``.

    Attributes
    ----------
    M, C : sympy.Matrix (n, n)
    V, G, F, h : sympy.Matrix (n, 1)
        Coriolis/centripetal, gravity, friction; ``h = V + G`` in one Newton-Euler pass.
    ID : sympy.Matrix (n, 1)
        ``M ddq + V + G + F`` by Newton-Euler, in ``ddq`` (for the Jacobians A, B).
    T, P : sympy.Expr
        Kinetic and potential energy (J).
    points : sympy.Matrix (3, n + 1)
        World coordinates (m) of every joint frame's origin, base to tip (a prismatic
        joint's after its travel), then the tip frame's origin.
    """

    arm: SerialArm
    tape: Tape
    M: sp.Matrix
    C: sp.Matrix
    V: sp.Matrix
    G: sp.Matrix
    F: sp.Matrix
    h: sp.Matrix
    ID: sp.Matrix
    T: sp.Expr
    P: sp.Expr
    points: sp.Matrix


def _inertia_terms(kin: Kinematics, vel, n: int):
    """M and C of the module docstring, summed body by body."""
    arm, tape = kin.arm, kin.tape
    M = [[sp.S.Zero] * n for _ in range(n)]
    C = [[sp.S.Zero] * n for _ in range(n)]
    parts = []
    for i, body in enumerate(kin.bodies):
        com = tape.vec(add(body.p, body.r))
        v_com = tape.vec(add(vel.v[i], cross(vel.w[i], body.r)))
        parts.append((arm.scale[i] * body.mass, arm.scale[i], body.I, vel.w[i],
                      point_jacobian(kin, vel, i, com, v_com)))
    last = len(kin.bodies) - 1
    v_tip = tape.vec(add(vel.v[last], cross(vel.w[last], sub(kin.tip, kin.bodies[last].p))))
    parts.append((arm.mp, None, None, None, point_jacobian(kin, vel, last, kin.tip, v_tip)))
    for mass, s, I, w, J in parts:
        cols = len(J.Jv)
        IJw = [tape.vec(matvec(I, J.Jw[k])) if s is not None else ZERO3 for k in range(cols)]
        for j in range(cols):
            for k in range(cols):
                term_c = mass * dot(J.Jv[j], J.dJv[k])
                if s is not None and J.Jw[j] is not ZERO3:
                    spin = add(matvec(I, J.dJw[k]), cross(w, IJw[k]))
                    term_c += s * dot(J.Jw[j], spin)
                C[j][k] += term_c
                if k >= j:
                    term_m = mass * dot(J.Jv[j], J.Jv[k])
                    if s is not None:
                        term_m += s * dot(J.Jw[j], IJw[k])
                    M[j][k] += term_m
    Mm = sp.zeros(n, n)
    for j in range(n):
        M[j][j] += arm.armature[j]
        for k in range(j, n):
            Mm[j, k] = Mm[k, j] = tape.let(M[j][k])
    Cm = sp.Matrix([[tape.let(C[j][k]) for k in range(n)] for j in range(n)])
    return Mm, Cm


def derive_serial(arm: SerialArm) -> SerialEquations:
    """Derive every term of the module docstring for ``arm``."""
    tape = Tape()
    n = arm.n
    kin = forward_kinematics(arm, tape)
    vel = velocities(kin, list(arm.dq))
    M, C = _inertia_terms(kin, vel, n)
    zeros = [sp.S.Zero] * n
    G = inverse_dynamics(kin, zeros, zeros, arm.g)
    V = inverse_dynamics(kin, list(arm.dq), zeros, sp.S.Zero)
    h = inverse_dynamics(kin, list(arm.dq), zeros, arm.g)
    F = sp.Matrix([b * dq + fc * sp.sign(dq)
                   for b, fc, dq in zip(arm.viscous, arm.coulomb, arm.dq)])
    ID = (inverse_dynamics(kin, list(arm.dq), list(arm.ddq), arm.g) + F
          + sp.Matrix([ia * a for ia, a in zip(arm.armature, arm.ddq)]))

    T = sp.S.Zero
    P = sp.S.Zero
    for i, body in enumerate(kin.bodies):
        v_com = add(vel.v[i], cross(vel.w[i], body.r))
        T += arm.scale[i] * (body.mass * dot(v_com, v_com) + dot(vel.w[i], matvec(body.I, vel.w[i])))
        P += arm.scale[i] * body.mass * (body.p[2] + body.r[2])
    last = len(kin.bodies) - 1
    v_tip = add(vel.v[last], cross(vel.w[last], sub(kin.tip, kin.bodies[last].p)))
    T += sum((ia * dq ** 2 for ia, dq in zip(arm.armature, arm.dq)), sp.S.Zero)
    T = tape.let((T + arm.mp * dot(v_tip, v_tip)) / 2)
    P = tape.let(arm.g * (P + arm.mp * kin.tip[2]))
    points = sp.Matrix([[b.p[r] for b in kin.bodies] + [kin.tip[r]] for r in range(3)])
    return SerialEquations(arm=arm, tape=tape, M=M, C=C, V=V, G=G, F=F, h=h, ID=ID, T=T, P=P,
                           points=points)

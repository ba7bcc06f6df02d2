"""Forward kinematics, velocities and Jacobians of a serial chain, in the world frame.

For joint ``i`` with constant placement ``(R0_i, p0_i)`` in the previous body's
frame and unit axis ``a_i`` (joint frame), at position ``q_i``:

    R_i = R_{i-1} R0_i Rot(a_i, q_i)   (revolute; Rot = I cos q + [a]x sin q + a a^T (1 - cos q))
    R_i = R_{i-1} R0_i,  p_i = o_i + z_i q_i   (prismatic)
    o_i = p_{i-1} + R_{i-1} p0_i,      z_i = R_{i-1} R0_i a_i,   p_i = o_i (revolute)

with ``R_{-1} = I``, ``p_{-1} = 0``. Velocities recurse as

    w_i = w_{i-1} + z_i dq_i (revolute),   v_i = v_{i-1} + w_{i-1} x (p_i - p_{i-1}) + z_i dq_i (prismatic).

The geometric Jacobian of a point ``x`` of body ``i`` has, for ``j <= i``, the columns
``Jv_j = z_j x (x - p_j)``, ``Jw_j = z_j`` (revolute) or ``Jv_j = z_j``, ``Jw_j = 0``
(prismatic), and its time derivative, with ``dz_j = w_j x z_j``,

    dJv_j = dz_j x (x - p_j) + z_j x (v_x - v_j),  dJw_j = dz_j   (revolute),   dJv_j = dz_j (prismatic).

Everything is named on a :class:`~derive.chain.tape.Tape`, so each quantity is formed once.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.chain.arm import SerialArm
from derive.chain.tape import (
    ZERO3,
    Tape,
    add,
    const,
    cross,
    matmul,
    matvec,
    scale,
    sub,
    transpose,
)

__all__ = ["Body", "Kinematics", "forward_kinematics", "Velocities", "velocities",
           "PointJacobian", "point_jacobian"]

_SNAP = 1e-15  # |entry| below this in a rotation or axis is rounding of an exact 0 (cos(pi/2))


def _snap(value):
    if isinstance(value, sp.Basic):
        return value
    value = float(value)
    for exact in (0.0, 1.0, -1.0):
        if abs(value - exact) <= _SNAP:
            return exact
    return value


def _rotation_about(a, c, s) -> tuple:
    x, y, z = a
    C = 1 - c
    return ((c + x * x * C, x * y * C - z * s, x * z * C + y * s),
            (y * x * C + z * s, c + y * y * C, y * z * C - x * s),
            (z * x * C - y * s, z * y * C + x * s, c + z * z * C))


@dataclass(frozen=True)
class Body:
    """Body ``i`` at configuration ``q`` (world frame).

    ``R`` body orientation, ``p`` origin (on the joint axis), ``z`` joint axis,
    ``r`` centre of mass relative to ``p``, ``I`` inertia about the centre of mass
    (unscaled), ``mass`` (unscaled), ``prismatic``.
    """

    R: tuple
    p: tuple
    z: tuple
    r: tuple
    I: tuple
    mass: sp.Expr
    prismatic: bool


@dataclass(frozen=True)
class Kinematics:
    """All bodies and the tip position ``tip`` (world, m)."""

    arm: SerialArm
    tape: Tape
    bodies: tuple
    tip: tuple


def forward_kinematics(arm: SerialArm, tape: Tape) -> Kinematics:
    """Positions, orientations, axes and world inertias of every body of ``arm``."""
    R_prev = ((sp.S.One, 0, 0), (0, sp.S.One, 0), (0, 0, sp.S.One))
    p_prev = ZERO3
    bodies = []
    for i, joint in enumerate(arm.chain.joints):
        R0 = tuple(tuple(const(_snap(v)) for v in row) for row in joint.origin.R)
        a = tuple(const(_snap(v)) for v in joint.axis)
        o = tape.vec(add(p_prev, matvec(R_prev, tuple(const(v) for v in joint.origin.p))))
        z = tape.vec(matvec(R_prev, tuple(const(_snap(v)) for v in joint.origin.R @ joint.axis)))
        q = arm.q[i]
        if joint.prismatic:
            R, p = tape.mat(matmul(R_prev, R0)), tape.vec(add(o, scale(q, z)))
        else:
            c, s = tape.let(sp.cos(q)), tape.let(sp.sin(q))
            R = tape.mat(matmul(R0, _rotation_about(a, c, s)))
            R = tape.mat(matmul(R_prev, R))
            p = o
        body = joint.body
        r = tape.vec(matvec(R, tuple(const(v) for v in body.com)))
        I_body = tuple(tuple(const(v) for v in row) for row in body.I)
        RI = tape.mat(matmul(R, I_body))
        I_world = matmul(RI, transpose(R))
        I_sym = tuple(tuple(I_world[min(j, k)][max(j, k)] for k in range(3)) for j in range(3))
        I_sym = tape.mat(I_sym)
        bodies.append(Body(R=R, p=p, z=z, r=r, I=I_sym, mass=const(body.mass),
                           prismatic=joint.prismatic))
        R_prev, p_prev = R, p
    tip_offset = tuple(const(v) for v in arm.chain.tip_frame.p)
    tip = tape.vec(add(p_prev, matvec(R_prev, tip_offset)))
    return Kinematics(arm=arm, tape=tape, bodies=tuple(bodies), tip=tip)


@dataclass(frozen=True)
class Velocities:
    """Angular velocity ``w`` and velocity ``v`` of each body origin (world, rad/s, m/s),
    and the rate ``dz = w x z`` of each joint axis."""

    w: tuple
    v: tuple
    dz: tuple


def velocities(kin: Kinematics, dq) -> Velocities:
    """The velocity recursion of the module docstring for joint rates ``dq``."""
    tape = kin.tape
    w, v, p_prev = ZERO3, ZERO3, ZERO3
    ws, vs, dzs = [], [], []
    for body, rate in zip(kin.bodies, dq):
        dzs.append(tape.vec(cross(w, body.z)))  # w_{i-1} x z_i = w_i x z_i
        v = add(v, cross(w, sub(body.p, p_prev)))
        if body.prismatic:
            v = add(v, scale(rate, body.z))
        else:
            w = tape.vec(add(w, scale(rate, body.z)))
        v = tape.vec(v)
        ws.append(w)
        vs.append(v)
        p_prev = body.p
    return Velocities(w=tuple(ws), v=tuple(vs), dz=tuple(dzs))


@dataclass(frozen=True)
class PointJacobian:
    """Columns ``j = 0..i`` of ``Jv, Jw`` and their time derivatives for one point."""

    Jv: tuple
    Jw: tuple
    dJv: tuple
    dJw: tuple


def point_jacobian(kin: Kinematics, vel: Velocities, i: int, x, vx) -> PointJacobian:
    """Jacobian columns of the point ``x`` (velocity ``vx``) of body ``i`` (module docstring)."""
    tape = kin.tape
    Jv, Jw, dJv, dJw = [], [], [], []
    for j in range(i + 1):
        body, dz = kin.bodies[j], vel.dz[j]
        if body.prismatic:
            Jv.append(body.z)
            Jw.append(ZERO3)
            dJv.append(dz)
            dJw.append(ZERO3)
        else:
            lever = tape.vec(sub(x, body.p))
            Jv.append(tape.vec(cross(body.z, lever)))
            Jw.append(body.z)
            dJv.append(tape.vec(add(cross(dz, lever), cross(body.z, sub(vx, vel.v[j])))))
            dJw.append(dz)
    return PointJacobian(tuple(Jv), tuple(Jw), tuple(dJv), tuple(dJw))

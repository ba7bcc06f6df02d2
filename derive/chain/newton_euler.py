"""Recursive Newton-Euler inverse dynamics of a serial chain (world frame, SymPy).

    tau = ID(q, dq, ddq) = M(q) ddq + V(q, dq) + G(q)

in O(n) named steps (Luh, Walker and Paul 1980; Featherstone, *Rigid Body Dynamics
Algorithms*, 2008, sec. 5.3). Gravity enters as an upward acceleration ``g e_z`` of
the base. Outward, for body ``i`` with ``d_i = p_i - p_{i-1}``:

    w_i = w_{i-1} + z_i dq_i,    al_i = al_{i-1} + z_i ddq_i + w_{i-1} x z_i dq_i     (revolute)
    a_i = a_{i-1} + al_{i-1} x d_i + w_{i-1} x (w_{i-1} x d_i)
          [+ z_i ddq_i + 2 w_{i-1} x z_i dq_i]                                      (prismatic)
    F_i = m_i (a_i + al_i x r_i + w_i x (w_i x r_i)),   N_i = I_i al_i + w_i x I_i w_i

and inward ``f_i = F_i + f_{i+1}``, ``n_i = N_i + r_i x F_i + n_{i+1} + d_{i+1} x f_{i+1}``
(moments about ``p_i``), ``tau_i = z_i . n_i`` (revolute) or ``z_i . f_i`` (prismatic).
The tip payload is a point mass on the last body. Passing ``dq = 0`` or
``ddq = 0`` or ``g = 0`` drops those terms exactly, which gives G, V and M ddq.
"""
from __future__ import annotations

import sympy as sp

from derive.chain.kinematics import Kinematics
from derive.chain.tape import ZERO3, add, cross, dot, matvec, scale, sub

__all__ = ["inverse_dynamics"]


def inverse_dynamics(kin: Kinematics, dq, ddq, g) -> sp.Matrix:
    """``tau`` (n, 1) for rates ``dq``, accelerations ``ddq`` and gravity ``g`` (module docstring)."""
    tape, arm = kin.tape, kin.arm
    w, al, a, p_prev = ZERO3, ZERO3, (sp.S.Zero, sp.S.Zero, g), ZERO3
    forces, moments, states = [], [], []
    for i, body in enumerate(kin.bodies):
        d = sub(body.p, p_prev)
        a = add(a, cross(al, d), cross(w, cross(w, d)))
        if body.prismatic:
            a = add(a, scale(ddq[i], body.z), scale(2 * dq[i], cross(w, body.z)))
        else:
            al = tape.vec(add(al, scale(ddq[i], body.z), scale(dq[i], cross(w, body.z))))
            w = tape.vec(add(w, scale(dq[i], body.z)))
        a = tape.vec(a)
        mass = arm.scale[i] * body.mass
        a_c = add(a, cross(al, body.r), cross(w, cross(w, body.r)))
        F = tape.vec(scale(mass, a_c))
        N = tape.vec(scale(arm.scale[i], add(matvec(body.I, al), cross(w, matvec(body.I, w)))))
        forces.append(F)
        moments.append(add(N, cross(body.r, F)))
        states.append((w, al, a))
        p_prev = body.p

    w, al, a = states[-1]
    r_tip = sub(kin.tip, kin.bodies[-1].p)
    F_tip = tape.vec(scale(arm.mp, add(a, cross(al, r_tip), cross(w, cross(w, r_tip)))))
    f, n = F_tip, tape.vec(cross(r_tip, F_tip))
    tau = [None] * len(kin.bodies)
    for i in reversed(range(len(kin.bodies))):
        body = kin.bodies[i]
        if i + 1 < len(kin.bodies):
            n = add(n, cross(sub(kin.bodies[i + 1].p, body.p), f))
        f = tape.vec(add(forces[i], f))
        n = tape.vec(add(moments[i], n))
        tau[i] = tape.let(dot(body.z, f if body.prismatic else n))
    return sp.Matrix(tau)

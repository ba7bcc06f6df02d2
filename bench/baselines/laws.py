"""The engine's closed loop restated in closed form with NumPy: plant, references, laws.

This is the common definition behind the NumPy, SciPy and python-control
baselines. The arithmetic follows the operation order of the CasADi model in
``generated/arm2/arm2.c`` (``f``, ``M``, ``V``, ``G``) and of the engine's step,
so that a fixed-step RK4 over it can reproduce the engine bit for bit. The
payload ``mp`` must be 0 (its terms are left out; adding an exact zero changes
nothing). No CasADi or SymPy is used here: the numbers that come from the
designed controllers (gains, ``F``, the linear model) are read off the
controller objects by :func:`law_from_controller`.

Conventions: ``x = [q1, q2, dq1, dq2]``, ``z = [x, xi]``, references
``r = [c, a, w, phi]`` per link with ``q_r = c + a sin(w t + phi)``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Reference", "reference", "plant_f", "model_M", "model_V", "model_G", "sign",
           "Law", "law_from_controller", "ClosedLoop"]

THIRD = 1.0 / 3.0


@dataclass(frozen=True)
class Reference:
    """Reference angles, rates and accelerations of both links, shape (2,) each."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


def reference(r: np.ndarray, t: float) -> Reference:
    """``q_r = c + a sin(w t + phi)``, ``dq_r = a w cos(.)``, ``ddq_r = -a w^2 sin(.)``."""
    c, a, w, phi = r[0::4], r[1::4], r[2::4], r[3::4]
    arg = w * t + phi
    sn = np.sin(arg)
    aw = a * w
    return Reference(q=c + a * sn, dq=aw * np.cos(arg), ddq=-((aw * w) * sn))


def plant_f(x: np.ndarray, tau: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``[dq; M(q)^-1 (tau - V(q, dq) - G(q))]`` of the 2-link arm of uniform rods (mp = 0).

    Parameters
    ----------
    x : ndarray (4,)
        ``[q1, q2, dq1, dq2]`` (rad, rad/s).
    tau : ndarray (2,)
        Joint torques (N m).
    p : ndarray (6,)
        ``[m1, m2, l1, l2, mp, g]``.
    """
    m1, m2, l1, l2, g = p[0], p[1], p[2], p[3], p[5]
    q1, q2, dq1, dq2 = x[0], x[1], x[2], x[3]
    c2, s2, c1, c12 = np.cos(q2), np.sin(q2), np.cos(q1), np.cos(q1 + q2)
    l1s, l2s = l1 * l1, l2 * l2
    M22 = l2s * (THIRD * m2)
    M11 = (((THIRD * l1s) * m1 + l1s * m2) + (THIRD * l2s) * m2) + ((l1 * l2) * m2) * c2
    M12 = l2 * (((THIRD * l2) * m2) + ((0.5 * l1) * m2) * c2)
    det = M11 * M22 - M12 * M12
    G1 = g * ((((0.5 * l1) * m1) * c1 + (l1 * m2) * c1) + ((0.5 * l2) * m2) * c12)
    rhs1 = (tau[0] - G1) + (((dq2 * l1) * l2) * (dq1 * m2 + (0.5 * dq2) * m2)) * s2
    h2 = 0.5 * m2
    rhs2 = (tau[1] - ((g * l2) * h2) * c12) - ((((dq1 * dq1) * l1) * l2) * h2) * s2
    a12 = M12 / det
    return np.array([dq1, dq2, (M22 / det) * rhs1 - a12 * rhs2, (M11 / det) * rhs2 - a12 * rhs1])


def model_M(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Inertia matrix ``M(q)`` (2, 2), kg m^2."""
    m1, m2, l1, l2 = p[0], p[1], p[2], p[3]
    l1s, l2s, c2 = l1 * l1, l2 * l2, np.cos(q[1])
    M11 = (((THIRD * l1s) * m1 + l1s * m2) + (THIRD * l2s) * m2) + ((l1 * l2) * m2) * c2
    M12 = l2 * (((THIRD * l2) * m2) + ((0.5 * l1) * m2) * c2)
    return np.array([[M11, M12], [M12, l2s * (THIRD * m2)]])


def model_V(q: np.ndarray, dq: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Coriolis and centripetal torques ``V(q, dq)`` (2,), N m."""
    m2, l1, l2, s2 = p[1], p[2], p[3], np.sin(q[1])
    return np.array([-((((dq[1] * l1) * l2) * (dq[0] * m2 + (0.5 * dq[1]) * m2)) * s2),
                     ((((dq[0] * dq[0]) * l1) * l2) * (0.5 * m2)) * s2])


def model_G(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Gravity torques ``G(q)`` (2,), N m."""
    m1, m2, l1, l2, g = p[0], p[1], p[2], p[3], p[5]
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    return np.array([g * ((((0.5 * l1) * m1) * c1 + (l1 * m2) * c1) + ((0.5 * l2) * m2) * c12),
                     ((g * l2) * (0.5 * m2)) * c12])


def sign(s: np.ndarray) -> np.ndarray:
    """``sign(s)`` with ``sign(0) = 0``."""
    return np.sign(s)


def _matvec(mat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``mat @ v`` summed left to right over the columns (the engine's order)."""
    out = mat[:, 0] * v[0]
    for j in range(1, mat.shape[1]):
        out = out + mat[:, j] * v[j]
    return out


@dataclass(frozen=True)
class Law:
    """The numbers of one designed controller, as the baselines need them.

    Attributes
    ----------
    name : {"ismc", "lqrt", "oismc"}
    n_states : int
        Size of ``xi``.
    pn : ndarray (6,)
        Nominal parameters of the controller's model terms.
    alpha1, alpha2, delta : ndarray (2,)
        ISMC gains per link, and the switching gain of ISMC and OISMC.
    K, F, A, B : ndarray
        LQRT gain (2, 6); OISMC gain (2, 4), ``F`` (2, 4) and design model
        ``A`` (4, 4), ``B`` (4, 2).
    """

    name: str
    n_states: int
    pn: np.ndarray
    alpha1: np.ndarray = field(default_factory=lambda: np.zeros(2))
    alpha2: np.ndarray = field(default_factory=lambda: np.zeros(2))
    delta: np.ndarray = field(default_factory=lambda: np.zeros(2))
    K: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)))
    F: np.ndarray = field(default_factory=lambda: np.zeros((2, 4)))
    A: np.ndarray = field(default_factory=lambda: np.zeros((4, 4)))
    B: np.ndarray = field(default_factory=lambda: np.zeros((4, 2)))


def _gain(ctl, name: str, fallback) -> np.ndarray:
    """Gain ``name`` from the controller's ``gains`` dict, else ``fallback``."""
    gains = getattr(ctl, "gains", None)
    value = gains[name] if isinstance(gains, dict) and name in gains else fallback
    if value is None:
        raise NotImplementedError(f"{ctl.name} has no gain {name!r}")
    return np.asarray(value, dtype=float)


def _per_link(value) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float).ravel(), (2,)).copy()


def law_from_controller(ctl, model) -> Law:
    """Read the gains of a controller designed by :func:`sim.studies.common.runs.design_controller`.

    Gains come from the controller's ``gains`` dict (name -> array), or, for
    controllers without one, from its settings and ``gain`` attribute. Only
    the readings the benchmark uses are supported (the ``paper`` variant):
    ISMC with ``sign(s)``, ``s_0 = 0`` and switching ``delta sign(s)``; OISMC
    with ``e = x - x_r``, no compensation and ``sign(s)``.

    Raises
    ------
    NotImplementedError
        For other controllers or readings, or a model other than the 2-link arm
        without payload.
    """
    pn = np.asarray(getattr(ctl, "_p", model.p), dtype=float)
    if model.n != 2 or model.p[4] != 0.0 or pn[4] != 0.0:
        raise NotImplementedError("baselines cover the 2-link arm with mp = 0 only")
    st = getattr(ctl, "settings", None)
    gains = getattr(ctl, "gains", {})
    if (isinstance(gains, dict) and "phi" in gains) or getattr(st, "boundary_layer", 0.0) != 0.0:
        raise NotImplementedError("baselines implement sign(s), not a boundary layer")
    if ctl.name == "ismc":
        if (st.surface, st.switching_scale) != ("paper", "identity"):
            raise NotImplementedError(f"ISMC reading {st} is not in the baselines")
        return Law("ismc", 4, pn, _per_link(_gain(ctl, "alpha1", st.alpha1)),
                   _per_link(_gain(ctl, "alpha2", st.alpha2)),
                   _per_link(_gain(ctl, "delta", st.delta)))
    if ctl.name == "lqrt":
        return Law("lqrt", 2, pn, K=_gain(ctl, "K", getattr(ctl, "gain", None)))
    if ctl.name == "oismc":
        if (st.error_sign, st.compensation) != ("state-minus-reference", "none"):
            raise NotImplementedError(f"OISMC reading {st} is not in the baselines")
        return Law("oismc", 4, pn, delta=_per_link(_gain(ctl, "delta", st.delta)),
                   K=_gain(ctl, "K_o", getattr(ctl, "gain", None)),
                   F=np.asarray(ctl.F, dtype=float), A=np.asarray(ctl._A, dtype=float),
                   B=np.asarray(ctl._B, dtype=float))
    raise NotImplementedError(f"controller {ctl.name!r} has no baseline")


class ClosedLoop:
    """Controller output and closed-loop derivative of one law on the plant.

    Parameters
    ----------
    law : Law
    r : ndarray (8,)
        References ``[c, a, w, phi]`` per link.
    p : ndarray (6,)
        Plant parameters.
    """

    def __init__(self, law: Law, r, p):
        self.law = law
        self.r = np.asarray(r, dtype=float)
        self.p = np.asarray(p, dtype=float)
        if self.p[4] != 0.0:
            raise NotImplementedError("baselines require the payload mp = 0")
        self.nz = 4 + law.n_states

    def initial_state(self, x0) -> np.ndarray:
        """``z0 = [x0, xi0]``; OISMC starts with ``xi = [0, F e(0)]``, the others at 0."""
        x0 = np.asarray(x0, dtype=float)
        xi = np.zeros(self.law.n_states)
        if self.law.name == "oismc":
            xi[2:] = _matvec(self.law.F, self._oismc_error(x0, reference(self.r, 0.0)))
        return np.concatenate([x0, xi])

    @staticmethod
    def _oismc_error(x, ref: Reference) -> np.ndarray:
        return np.array([x[0] - ref.q[0], x[1] - ref.q[1], x[2] - ref.dq[0], x[3] - ref.dq[1]])

    def _oismc_nominal(self, e) -> np.ndarray:
        return -_matvec(self.law.K, e)

    def output(self, z, ref: Reference) -> np.ndarray:
        """Torque ``u`` (2,) at state ``z`` and reference sample ``ref``."""
        L = self.law
        x, xi = z[:4], z[4:]
        if L.name == "ismc":
            q, dq = x[:2], x[2:]
            e, de = ref.q - q, ref.dq - dq
            v = (ref.ddq + L.alpha1 * de) + L.alpha2 * e
            M, V, G = model_M(q, L.pn), model_V(q, dq, L.pn), model_G(q, L.pn)
            u_eq = (_matvec(M, v) + V) + G
            s = ((de + L.alpha1 * e) + L.alpha2 * xi[:2]) - xi[2:]
            return u_eq + L.delta * sign(s)
        if L.name == "lqrt":
            return -_matvec(L.K, z)
        e = self._oismc_error(x, ref)
        s = (_matvec(L.F, e) - xi[2:]) - xi[:2]
        return self._oismc_nominal(e) - L.delta * sign(s)

    def integrand(self, z, ref: Reference) -> np.ndarray:
        """``d xi / dt`` at state ``z`` and reference sample ``ref``."""
        L = self.law
        if L.name == "ismc":
            return np.concatenate([ref.q - z[:2], np.zeros(2)])
        if L.name == "lqrt":
            return ref.q - z[:2]
        e = self._oismc_error(z, ref)
        rate = _matvec(L.A, e) + _matvec(L.B, self._oismc_nominal(e))
        return np.concatenate([_matvec(L.F, rate), np.zeros(2)])

    def derivative(self, z, u, ref: Reference) -> np.ndarray:
        """``dz/dt = [f(x, u, p); integrand]`` with ``u`` held."""
        return np.concatenate([plant_f(z, u, self.p), self.integrand(z, ref)])

"""Physically consistent standard parameters: a semidefinite programme (CVXPY, Clarabel).

A body's 10 parameters (``m``, ``h = m c``, inertia ``J`` about the frame's origin) belong
to some mass distribution exactly when its **pseudo-inertia**

    P(pi_i) = [[ tr(J)/2 1 - J,  h ],
               [ h^T,            m ]]          (4 x 4, linear in pi_i)

is positive semidefinite (Wensing, Kim and Slotine, 2017); ``P >= margin 1`` asks for a
body with some volume, and then its mass is positive and its inertia about the centre of
mass satisfies the triangle inequalities. The estimate solves

    min  |S (W_b B pi - y)|^2 / r  +  lambda |pi - pi_urdf|^2 / |pi_urdf|^2
    s.t. P(pi_i) >= margin 1 (every body),   b, fc, ia >= 0,

``S`` the WLS weights (each joint's residual scaled to unit variance), ``B`` the
base-parameter map, ``r`` the number of base parameters. Up to a constant the data term is
the squared Mahalanobis distance of ``B pi`` from the WLS estimate over ``r`` (at most about
1 at the true parameters, whatever the units and the noise, which keeps the programme well
scaled for the solver). At the optimum it says how the WLS estimate is judged: 0 (below
:data:`ADMITS`) when it is physically consistent itself, else how far, in its standard
deviations, the nearest physical parameters lie. It is written with the QR factor ``R`` of
``S W_b`` (``r`` x ``r``), so the programme's size does not grow with the samples, and in
whitened coordinates: with ``beta_ls`` the WLS estimate, ``pi_0`` the standard parameters
nearest the URDF's with ``B pi_0 = beta_ls`` and ``N`` a basis of the null space of ``B``,

    pi = pi_0 + B^+ R^-1 v + N z,     |S (W_b B pi - y)|^2 = |v|^2 + const,

so the data term is ``|v|^2 / r`` whatever the number of samples (written as
``|R B pi - c|^2`` its curvature grows with the samples while the regulariser's does not,
and Clarabel stopped short, ``optimal_inaccurate``, on Panda's 60 s at 1 kHz). The
regulariser pulls the parameters the data cannot see (and only those, for a small
``lambda``) towards the URDF's values.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["ConsistencySettings", "ConsistentFit", "consistent_fit", "pseudo_inertia",
           "consistency", "closest_standard", "ADMITS"]

#: The least-squares estimate counts as physically consistent when the consistent fit lies
#: within this squared Mahalanobis distance of it, per base parameter (solver tolerance).
ADMITS = 1e-4


@dataclass(frozen=True)
class ConsistencySettings:
    """``regularisation`` (lambda, relative), ``margin`` (kg m^2, the smallest eigenvalue
    asked of each pseudo-inertia) and the CVXPY ``solver``."""

    regularisation: float = 1e-4
    margin: float = 1e-6
    solver: str = "CLARABEL"

    def __post_init__(self):
        for name in ("regularisation", "margin"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"ConsistencySettings: {name} = {value!r} must be >= 0")


@dataclass(frozen=True)
class ConsistentFit:
    """The SDP's standard parameters ``pi`` (P,), its status, each body's smallest
    pseudo-inertia eigenvalue ``min_eigenvalues`` (n,), and ``distance``, the squared
    Mahalanobis distance of ``B pi`` from the WLS estimate over ``r``: 0 when the WLS
    estimate is itself physically consistent (up to :data:`ADMITS`), larger the further
    from any physical arm it is, in its own standard deviations."""

    pi: np.ndarray
    status: str
    min_eigenvalues: np.ndarray
    regularisation: float
    margin: float
    distance: float

    @property
    def least_squares_consistent(self) -> bool:
        return self.distance <= ADMITS


def pseudo_inertia(body) -> np.ndarray:
    """The 4 x 4 pseudo-inertia of one body's 10 parameters (module docstring)."""
    m, hx, hy, hz, xx, xy, yy, xz, yz, zz = body
    J = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    P = np.zeros((4, 4))
    P[:3, :3] = np.trace(J) / 2 * np.eye(3) - J
    P[:3, 3] = P[3, :3] = hx, hy, hz
    P[3, 3] = m
    return P


def consistency(pi, n: int) -> np.ndarray:
    """Each body's smallest pseudo-inertia eigenvalue (negative: no mass distribution)."""
    pi = np.asarray(pi, dtype=float)
    return np.array([np.linalg.eigvalsh(pseudo_inertia(pi[10 * i: 10 * i + 10]))[0]
                     for i in range(n)])


def closest_standard(base, beta, pi_urdf) -> np.ndarray:
    """The standard parameters nearest the URDF's with the base parameters ``beta``:
    ``pi_urdf + B^+ (beta - B pi_urdf)`` (how a plain least-squares fit is judged)."""
    return pi_urdf + np.linalg.pinv(base.B) @ (beta - base.B @ pi_urdf)


def _pseudo_expr(cp, body):
    m, hx, hy, hz, xx, xy, yy, xz, yz, zz = (body[k] for k in range(10))
    half = (xx + yy + zz) / 2
    return cp.bmat([[half - xx, -xy, -xz, hx],
                    [-xy, half - yy, -yz, hy],
                    [-xz, -yz, half - zz, hz],
                    [hx, hy, hz, m]])


def consistent_fit(Wb, y, weights, base, pi_urdf, n: int,
                   settings: ConsistencySettings = ConsistencySettings()) -> ConsistentFit:
    """Solve the module docstring's SDP; ``Wb`` joint-major (N n, r), ``weights`` (n,)."""
    import cvxpy as cp

    scale = np.repeat(np.asarray(weights, dtype=float), Wb.shape[0] // n)
    Q, R = np.linalg.qr(Wb * scale[:, None])
    c = Q.T @ (y * scale)
    data_norm = float(base.rank)
    prior_norm = float(pi_urdf @ pi_urdf) or 1.0
    beta_ls = np.linalg.solve(R, c)
    pi_0 = closest_standard(base, beta_ls, pi_urdf)
    null = np.linalg.svd(base.B)[2][base.rank:].T
    v, z = cp.Variable(base.rank), cp.Variable(null.shape[1])
    pi = pi_0 + np.linalg.pinv(base.B) @ np.linalg.solve(R, np.eye(base.rank)) @ v + null @ z
    objective = (cp.sum_squares(v) / data_norm
                 + settings.regularisation * cp.sum_squares(pi - pi_urdf) / prior_norm)
    constraints = [pi[10 * n:] >= 0]
    margin = settings.margin * np.eye(4)
    for i in range(n):
        P = _pseudo_expr(cp, pi[10 * i: 10 * i + 10])
        constraints.append((P + P.T) / 2 - margin >> 0)
    problem = cp.Problem(cp.Minimize(objective), constraints)
    try:
        problem.solve(solver=settings.solver)
    except cp.error.SolverError as err:
        raise RuntimeError(f"the consistent fit failed ({settings.solver}: {err})") from None
    if v.value is None or z.value is None:
        raise RuntimeError(f"the consistent fit failed: {problem.status}")
    if problem.status != "optimal":
        warnings.warn(f"the consistent fit ended {problem.status} ({settings.solver}); its "
                      "estimate may be less accurate than the solver's tolerance", stacklevel=2)
    value = np.asarray(pi.value, dtype=float)
    distance = float(np.sum((R @ (base.B @ value - beta_ls)) ** 2) / data_norm)
    return ConsistentFit(pi=value, status=str(problem.status),
                         min_eigenvalues=consistency(value, n),
                         regularisation=settings.regularisation, margin=settings.margin,
                         distance=distance)


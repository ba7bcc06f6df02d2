"""A "true" arm that differs from its URDF, and the data a robot running it would record
(tests and bench only).

The true arm: every body's mass times ``1 +- (10 to 20) %`` (seeded), its centre of mass moved by
1 to 2 cm in a random direction, its inertia about the centre of mass scaled with its mass,
a 1 kg payload at the tip, and per joint viscous friction 0.2-1 N m s/rad, Coulomb
friction 0.5-2 N m and armature 0.01-0.1 kg m^2. The data: its torques ``Y pi_true``
along a trajectory, sampled at 1 kHz, with white torque noise (``torque_noise`` N m) and
encoder quantisation (``encoder_bits`` per turn), as a hardware profile's ``[sensor]`` and
torque noise make them.
"""
from __future__ import annotations

import numpy as np

from sim.identification.consistent import consistency

__all__ = ["true_parameters", "record", "write_csv"]


def _body(m, h, J):
    c = h / m
    return c, J - m * (c @ c * np.eye(3) - np.outer(c, c))


def _pack(m, c, Ic):
    J = Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
    return [m, *(m * c), J[0, 0], J[0, 1], J[1, 1], J[0, 2], J[1, 2], J[2, 2]]


def true_parameters(model, seed: int = 7) -> np.ndarray:
    """The standard parameters of the module docstring's true arm."""
    rng = np.random.default_rng(seed)
    n = model.n
    pi0 = np.asarray(model.functions["pi"](model.p)).ravel()
    payload = np.asarray(model.functions["pi"](model.with_parameters({"mp": 1.0}).p)).ravel() - pi0
    out = []
    for i in range(n):
        m, *rest = pi0[10 * i: 10 * i + 10]
        h, J = np.array(rest[:3]), np.array([[rest[3], rest[4], rest[6]], [rest[4], rest[5], rest[7]],
                                             [rest[6], rest[7], rest[8]]])
        c, Ic = _body(m, h, J)
        scale = 1 + rng.choice([-1, 1]) * rng.uniform(0.1, 0.2)
        d = rng.normal(size=3)
        c = c + d / np.linalg.norm(d) * rng.uniform(0.01, 0.02)
        out += _pack(m * scale, c, Ic * scale)
    pi = np.array(out)
    pi[10 * (n - 1): 10 * n] += payload[10 * (n - 1): 10 * n]
    friction = np.concatenate([rng.uniform(0.2, 1.0, n), rng.uniform(0.5, 2.0, n),
                               rng.uniform(0.01, 0.1, n)])
    pi = np.concatenate([pi, friction])
    if not (consistency(pi, n) > 0).all():
        raise ValueError("the perturbed arm is not physically consistent")
    return pi


def record(regressor, trajectory, duration: float, pi, torque_noise: float = 0.2,
           encoder_bits: int = 18, rate: float = 1000.0, seed: int = 8):
    """``t, q_measured, tau_measured, tau_true`` along ``trajectory`` (a callable t -> q, dq,
    ddq) for ``duration`` s at ``rate`` Hz."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration * rate))) / rate
    q, dq, ddq = trajectory(t)
    tau = regressor.torques(pi, q, dq, ddq)
    step = 2 * np.pi / 2 ** encoder_bits
    q_meas = np.round(q / step) * step
    return t, q_meas, tau + rng.normal(0.0, torque_noise, tau.shape), tau


def write_csv(path, joints, t, q, tau) -> None:
    header = ",".join(["t"] + [f"q_{j}" for j in joints] + [f"tau_{j}" for j in joints])
    np.savetxt(path, np.column_stack([t, q, tau]), delimiter=",", header=header, comments="",
               fmt="%.17g")

"""Rigid transforms and rigid-body inertias in plain floating point (no SymPy).

A transform ``T = (R, p)`` maps coordinates in a child frame to its parent frame:
``x_parent = R x_child + p``. URDF's ``rpy = (r, p, y)`` is the fixed-axis
roll-pitch-yaw rotation ``R = Rz(y) Ry(p) Rx(r)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Transform", "rpy_matrix", "Inertial", "combine_inertials"]


def rpy_matrix(rpy) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` for URDF's ``rpy = (roll, pitch, yaw)`` (rad)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp_, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
        [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
        [-sp_, cp * sr, cp * cr],
    ])


@dataclass(frozen=True)
class Transform:
    """``x_parent = R x_child + p`` (R (3, 3), p (3,) in m)."""

    R: np.ndarray
    p: np.ndarray

    @staticmethod
    def identity() -> "Transform":
        return Transform(np.eye(3), np.zeros(3))

    @staticmethod
    def from_origin(xyz, rpy) -> "Transform":
        """A URDF ``<origin xyz rpy>``."""
        return Transform(rpy_matrix(rpy), np.asarray(xyz, dtype=float))

    def __matmul__(self, other: "Transform") -> "Transform":
        """``self ∘ other``: first ``other`` (grandchild -> child), then ``self``."""
        return Transform(self.R @ other.R, self.R @ other.p + self.p)


@dataclass(frozen=True)
class Inertial:
    """Mass (kg), centre of mass ``com`` (3,) m and inertia ``I`` (3, 3) kg m^2 about the
    centre of mass, both in the frame of the body that carries them."""

    mass: float
    com: np.ndarray
    I: np.ndarray

    @staticmethod
    def zero() -> "Inertial":
        return Inertial(0.0, np.zeros(3), np.zeros((3, 3)))

    def moved(self, T: Transform) -> "Inertial":
        """The same body described in the parent frame of ``T``."""
        return Inertial(self.mass, T.R @ self.com + T.p, T.R @ self.I @ T.R.T)


def combine_inertials(parts) -> Inertial:
    """One rigid body from several, all in one frame (parallel-axis theorem)."""
    parts = [b for b in parts if b.mass > 0 or np.any(b.I)]
    if len(parts) == 1:
        return parts[0]
    mass = sum(b.mass for b in parts)
    if mass == 0:
        return Inertial(0.0, np.zeros(3), sum((b.I for b in parts), np.zeros((3, 3))))
    com = sum(b.mass * b.com for b in parts) / mass
    I = np.zeros((3, 3))
    for b in parts:
        d = b.com - com
        I += b.I + b.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return Inertial(mass, com, I)

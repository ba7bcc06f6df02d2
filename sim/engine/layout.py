"""Every packed vector of the engine, described once and indexed by name.

Per-link records (link-major: entry ``len(fields) * i + j`` is field ``j`` of link ``i``):

- ``r``, the reference of each link, :data:`REFERENCE` = ``[offset, amplitude, omega, phase]``
  with ``q_r(t) = offset + amplitude sin(omega t + phase)`` (rad, rad, rad/s, rad);
- ``d``, the torque disturbance of each joint, :data:`DISTURBANCE` = ``[step, t_on, sine, omega]``
  with ``d(t) = step [t_k >= t_on] + sine sin(omega t)`` (N m, s, N m, rad/s).

Blocks (field-major: each name owns one contiguous slice):

- ``z``, one sample of the closed loop, ``[k, x, xi]``: the step counter (``t = k dt``), the
  plant state ``x = [q, dq]`` (2n; rad, rad/s) and the controller's states ``xi`` (n_xi);
- ``w``, one control step's exogenous sample, ``[noise_q, noise_dq, torque]`` (n each; rad,
  rad/s, N m).

:class:`RunLayout` names the inputs and outputs of the horizon function
``run(x0, p, r, d, theta[, w]) -> (z0, z, u)`` and of its ``step``; the graph, the C driver
and the simulator all wire them through it, never by position.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["PerLink", "Blocks", "Port", "RunLayout", "REFERENCE", "DISTURBANCE",
           "sample_layout", "exogenous_layout", "RUN_OUTPUTS"]


@dataclass(frozen=True)
class PerLink:
    """A vector holding the same record for every link, link-major."""

    fields: tuple[str, ...]

    def size(self, n: int) -> int:
        return len(self.fields) * n

    def pack(self, records) -> np.ndarray:
        """``records[i][name]`` (one mapping per link) as one flat vector."""
        return np.array([float(rec[name]) for rec in records for name in self.fields])

    def column(self, v, name: str, n: int):
        """Field ``name`` of every link from the CasADi vector ``v``, shape (n, 1)."""
        import casadi as ca

        j, width = self.fields.index(name), len(self.fields)
        return ca.vertcat(*[v[width * i + j] for i in range(n)])

    def values(self, v, name: str) -> np.ndarray:
        """Field ``name`` of every link from the NumPy vector ``v``, shape (n,)."""
        return np.asarray(v, dtype=float)[self.fields.index(name)::len(self.fields)]


REFERENCE = PerLink(("offset", "amplitude", "omega", "phase"))
DISTURBANCE = PerLink(("step", "t_on", "sine", "omega"))


@dataclass(frozen=True)
class Blocks:
    """A vector made of named contiguous blocks, in order."""

    names: tuple[str, ...]
    sizes: tuple[int, ...]

    @classmethod
    def of(cls, **sizes: int) -> "Blocks":
        return cls(tuple(sizes), tuple(int(s) for s in sizes.values()))

    @property
    def size(self) -> int:
        return sum(self.sizes)

    def slice(self, name: str) -> slice:
        """Where block ``name`` sits: index CasADi vectors ``v[s]``, NumPy rows ``a[..., s]``."""
        i = self.names.index(name)
        start = sum(self.sizes[:i])
        return slice(start, start + self.sizes[i])

    def split(self, v) -> dict:
        """``{name: v[slice]}`` of a CasADi column vector."""
        return {name: v[self.slice(name)] for name in self.names}


def sample_layout(n: int, n_xi: int) -> Blocks:
    """``z = [k, x (2n), xi (n_xi)]``."""
    return Blocks.of(k=1, x=2 * n, xi=n_xi)


def exogenous_layout(n: int) -> Blocks:
    """``w = [noise_q (n), noise_dq (n), torque (n)]`` per control step."""
    return Blocks.of(noise_q=n, noise_dq=n, torque=n)


@dataclass(frozen=True)
class Port:
    """One input of the horizon function: ``rows`` entries, or ``rows`` per control step."""

    name: str
    rows: int
    per_step: bool
    meaning: str


RUN_OUTPUTS = ("z0", "z", "u")


@dataclass(frozen=True)
class RunLayout:
    """Inputs and outputs of ``run`` and ``step`` for one model, controller and options.

    ``run(x0, p, r, d, theta[, w]) -> (z0 (nz, 1), z (nz, N), u (n, N))``;
    ``step(z, p, r, d, theta[, w]) -> (z_next, u)``: the step takes the sample ``z`` in
    place of ``x0`` and one column of each per-step input.
    """

    n: int
    sample: Blocks
    inputs: tuple[Port, ...]

    @classmethod
    def build(cls, n: int, n_p: int, n_xi: int, n_theta: int, exogenous: bool) -> "RunLayout":
        ports = [Port("x0", 2 * n, False, "initial state [q, dq] (rad, rad/s)"),
                 Port("p", n_p, False, "plant parameters, manifest order"),
                 Port("r", REFERENCE.size(n), False, "references, REFERENCE per link"),
                 Port("d", DISTURBANCE.size(n), False, "torque disturbance, DISTURBANCE per joint"),
                 Port("theta", n_theta, False, "runtime gains (empty when baked in)")]
        if exogenous:
            ports.append(Port("w", exogenous_layout(n).size, True,
                              "per-step [noise_q, noise_dq, torque] (rad, rad/s, N m)"))
        return cls(n, sample_layout(n, n_xi), tuple(ports))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.inputs)

    def port(self, name: str) -> Port:
        return self.inputs[self.names.index(name)]

    @property
    def step_inputs(self) -> tuple[str, ...]:
        """Input names of ``step``: ``z`` first, then every run input but ``x0``."""
        return ("z",) + tuple(name for name in self.names if name != "x0")

    @property
    def init_inputs(self) -> tuple[str, ...]:
        """Input names of ``init``: ``(x0, r, theta) -> xi0``."""
        return ("x0", "r", "theta")

    def ordered(self, values: Mapping[str, np.ndarray], steps: int) -> list[np.ndarray]:
        """The run's arguments in port order, each checked against its port's shape.

        Per-step inputs are (steps, rows) C-ordered arrays, which is CasADi's
        column-major (rows, steps).
        """
        unknown = sorted(set(values) - set(self.names))
        if unknown:
            raise ValueError(f"unknown run input(s) {unknown}; the run takes {list(self.names)}")
        out = []
        for port in self.inputs:
            value = np.ascontiguousarray(values[port.name], dtype=float)
            shape = (steps, port.rows) if port.per_step else (port.rows,)
            if value.shape != shape:
                raise ValueError(f"{port.name} ({port.meaning}) must have shape {shape}, "
                                 f"got {value.shape}")
            out.append(value)
        return out

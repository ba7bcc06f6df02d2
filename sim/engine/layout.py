"""Every packed vector of the engine, described once and indexed by name.

Per-link records (link-major: entry ``len(fields) * i + j`` is field ``j`` of link ``i``):

- ``r``, the reference of each link, :data:`REFERENCE` = ``[offset, amplitude, omega, phase]``
  with ``q_r(t) = offset + amplitude sin(omega t + phase)`` (rad, rad, rad/s, rad);
- ``d``, the torque disturbance of each joint, :data:`DISTURBANCE` = ``[step, t_on, sine, omega]``
  with ``d(t) = step [t_k >= t_on] + sine sin(omega t)`` (N m, s, N m, rad/s).

Blocks (field-major: each name owns one contiguous slice):

- ``z``, the state the closed loop carries from step to step (:func:`sample_layout`):
  ``[k, x, xi, u_last, <sampled-controller state>, <metric accumulators>, ref]``, with the
  step counter ``k`` (``t = k dt``), the plant state ``x = [q, dq]`` (2n; rad, rad/s), the
  controller's states ``xi`` (n_xi), the applied torque of the last step ``u_last``
  (n, N m), the accumulators of :mod:`sim.engine.online_metrics` and the reference sample
  at ``t_k``, ``ref = [q_r, dq_r, ddq_r]`` (n each; rad, rad/s, rad/s^2), computed once by
  the step before (where it measured sample k) and read by the law;
- ``w``, one control step's exogenous sample, ``[noise_q, noise_dq, torque]`` (n each; rad,
  rad/s, N m), and, for a loop built with ``LoopOptions.reference_stream``, the reference at
  the step's RK4 stage times ``[ref_half, ref_next]`` (:func:`exogenous_layout`);
- ``r0``, with the reference stream only: the reference sample at ``t = 0``,
  ``[q_r, dq_r, ddq_r]`` (n each), from which ``init`` starts;
- ``hw``, the hardware inputs (:func:`hardware_layout`), ``m``, the metric settings
  (:data:`METRIC_SETTINGS`).

:class:`RunLayout` names the inputs and outputs of the closed-loop ``step`` and ``init``;
the graph, the C driver and the simulator all wire them through it, never by position.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["PerLink", "Blocks", "Port", "LoopOptions", "RunLayout", "REFERENCE", "reference_input",
           "reference_flags",
           "DISTURBANCE",
           "METRIC_SETTINGS", "sample_layout", "exogenous_layout", "hardware_layout",
           "accumulator_layout", "STEP_OUTPUTS", "RECORDED"]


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


def reference_input(scenario) -> np.ndarray:
    """The engine's reference input ``r`` (4n,) of a :class:`sim.core.scenarios.Scenario`:
    each link's ``offset, amplitude, omega, phase`` (:data:`REFERENCE` order; rad, rad/s)."""
    return np.array([getattr(ref, name) for ref in scenario.references for name in REFERENCE.fields],
                    dtype=float)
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

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def slice(self, name: str) -> slice:
        """Where block ``name`` sits: index CasADi vectors ``v[s]``, NumPy rows ``a[..., s]``."""
        i = self.names.index(name)
        start = sum(self.sizes[:i])
        return slice(start, start + self.sizes[i])

    def split(self, v) -> dict:
        """``{name: v[slice]}`` of a CasADi column vector (or a NumPy vector)."""
        return {name: v[self.slice(name)] for name in self.names}

    def pack(self, **parts):
        """The CasADi column ``[parts[name] for name in names]``; every block must be given."""
        import casadi as ca

        missing = [name for name in self.names if name not in parts]
        if missing:
            raise ValueError(f"blocks {missing} not given")
        return ca.vertcat(*[parts[name] for name in self.names])


#: Metric settings ``m``: the tail of the steady-state error starts at ``tail_start`` s, the
#: maximum error is taken from ``max_error_from`` s, and a state above ``bound`` (rad, rad/s)
#: or not finite ends the run's validity.
METRIC_SETTINGS = Blocks.of(tail_start=1, max_error_from=1, bound=1)


@dataclass(frozen=True)
class LoopOptions:
    """Structural choices of the closed loop (each one is its own compiled code).

    Attributes
    ----------
    runtime_gains : bool
        The controller's gains are an input ``theta`` instead of constants.
    exogenous : bool
        A per-step input ``w`` of measurement noise and torque (see :func:`exogenous_layout`).
    sampled : bool
        The law is a sampled-data controller (control period, delay, encoder, rate filter of
        :mod:`sim.engine.hardware`) instead of the continuous-time law evaluated at every step.
    delay_slots : int
        Capacity of the delay line of a sampled controller, in control periods.
    disturbance : bool
        The torque disturbance ``d`` acts on the plant (without it the input is ignored, and
        the simulator refuses a non-zero one).
    plant_effects : bool
        The torque limit and the joint friction of ``hw`` act (without them the applied
        torque is the command and the joints are frictionless, and the simulator refuses
        ``hw`` that sets either).
    reference_stream : bool
        The references arrive as samples with ``w`` (at ``t_k + dt/2`` and ``t_k + dt``) and
        ``r0`` (at 0), so that any reference (via points, a recording) can be run, instead of
        the sines and steps ``r`` describes; ``r`` then only tells the measures which joints
        step and to what (:func:`reference_flags`).
    armature : bool
        The rotors' reflected inertia ``hw["armature"]`` is added to the diagonal of the
        plant's M(q) (without it the plant is the model's, and the simulator refuses ``hw``
        that sets one).
    regroup : bool
        The plant's arithmetic regrouped for speed (:mod:`sim.engine.collect`: coefficients
        in the parameters alone, computed once per run; one division per output of the
        solve) and the last RK4 stage's reference shared with sample k+1's. The results equal
        those of the loop without it to rounding, not bit for bit. Faster on the planar arms'
        expanded models, slower on URDF chains (their LDL^T solve is written out term by
        term), so the simulator and the export choose it per model
        (:func:`sim.engine.graph.default_regroup`); False here is the loop as the model
        was derived.
    """

    runtime_gains: bool = False
    exogenous: bool = False
    sampled: bool = False
    delay_slots: int = 0
    disturbance: bool = False
    plant_effects: bool = False
    reference_stream: bool = False
    armature: bool = False
    regroup: bool = False

    def __post_init__(self):
        if self.delay_slots < 0 or (self.delay_slots and not self.sampled):
            raise ValueError(f"delay_slots = {self.delay_slots!r} needs a sampled controller "
                             "and must be >= 0")


def exogenous_layout(n: int, exogenous: bool = True, reference_stream: bool = False) -> Blocks:
    """``w`` per step: ``[noise_q (n), noise_dq (n), torque (n)]`` with ``exogenous``, then
    with ``reference_stream`` the reference samples ``ref_half`` at ``t_k + dt/2`` and
    ``ref_next`` at ``t_k + dt``, each ``[q_r, dq_r, ddq_r]`` (3n; rad, rad/s, rad/s^2)."""
    sizes = {"noise_q": n, "noise_dq": n, "torque": n} if exogenous else {}
    if reference_stream:
        sizes.update(ref_half=3 * n, ref_next=3 * n)
    return Blocks.of(**sizes)


def reference_flags(steps: dict[int, float], n: int) -> np.ndarray:
    """``r`` (:data:`REFERENCE`) of a loop whose references are streamed: for each joint ``i``
    in ``steps`` a constant reference at ``steps[i]`` (a step, which the measures
    characterise), for every other joint a placeholder that is not a step (amplitude 1,
    never evaluated)."""
    records = [{"offset": steps[i], "amplitude": 0.0, "omega": 0.0, "phase": 0.0} if i in steps
               else {"offset": 0.0, "amplitude": 1.0, "omega": 0.0, "phase": 0.0}
               for i in range(n)]
    return REFERENCE.pack(records)


def hardware_layout(n: int) -> Blocks:
    """``hw``: ``torque_limit`` (n, N m; inf for none), ``viscous`` (n, N m s/rad), ``coulomb``
    (n, N m), and for a sampled controller ``period_steps`` (control period in steps),
    ``delay`` (periods), ``resolution`` (n, encoder step per joint, rad; 0 for exact
    positions) and ``rate_alpha`` (pole of the rate filter per period; -1 for exact rates);
    last ``max_velocity`` (n, the drive's no-load speed at the joint, rad/s; inf for none)
    and ``armature`` (n, the rotor's inertia reflected to the joint, kg m^2)."""
    return Blocks.of(torque_limit=n, viscous=n, coulomb=n, period_steps=1, delay=1,
                     resolution=n, rate_alpha=1, max_velocity=n, armature=n)


def sampled_state_layout(n: int, delay_slots: int) -> Blocks:
    """State of a sampled controller: the held command, the phase in the control period,
    the last measured angles and filtered rates, and the delay line (newest first)."""
    return Blocks.of(u_cmd=n, phase=1, q_prev=n, v_filt=n, delay_line=delay_slots * n)


def accumulator_layout(n: int) -> Blocks:
    """The metric accumulators of :mod:`sim.engine.online_metrics` (per joint, then shared)."""
    per_joint = ("e2", "u2", "tv", "sign_changes", "sign_last", "reversals", "dsign_last",
                 "max_error", "before_lo", "before_hi", "after_out", "rel_max", "rel_min",
                 "tail_sum", "y0")
    return Blocks.of(**{name: n for name in per_joint}, tail_count=1, bad=1, valid=1)


def sample_layout(n: int, n_xi: int, options: LoopOptions = LoopOptions()) -> Blocks:
    """``z``, the carried state (see the module docstring)."""
    sizes = {"k": 1, "x": 2 * n, "xi": n_xi, "u_last": n}
    if options.sampled:
        hold = sampled_state_layout(n, options.delay_slots)
        sizes["hold"] = hold.size
    sizes["acc"] = accumulator_layout(n).size
    sizes["ref"] = 3 * n
    return Blocks.of(**sizes)


#: Outputs of ``step``: the next carried state, the torque applied over the step (after
#: saturation, held) and the torque the law last commanded (before saturation and delay).
STEP_OUTPUTS = ("z_next", "u", "u_cmd")
#: The blocks of ``z`` a recorded trajectory keeps, in order.
RECORDED = ("x", "xi")


@dataclass(frozen=True)
class Port:
    """One input of ``step``: ``rows`` entries, or ``rows`` per control step.

    ``values`` says what its entries may be: ``"finite"``; ``"not nan"`` (an infinite entry
    means "none", as a torque limit); ``"any"`` (a non-finite initial state is a run that
    diverges at t = 0).
    """

    name: str
    rows: int
    per_step: bool
    meaning: str
    values: str = "finite"


@dataclass(frozen=True)
class RunLayout:
    """Inputs and outputs of the closed loop for one model, controller and options.

    ``step(z, p, r, d, theta, hw, m[, w]) -> (z_next, u, u_cmd)`` advances ``z`` by one
    control step; ``init(x0, r, theta, hw, m) -> z0`` builds the first ``z``.
    """

    n: int
    options: LoopOptions
    sample: Blocks
    inputs: tuple[Port, ...]

    @classmethod
    def build(cls, n: int, n_p: int, n_xi: int, n_theta: int,
              options: LoopOptions = LoopOptions()) -> "RunLayout":
        ports = [Port("x0", 2 * n, False, "initial state [q, dq] (rad, rad/s)", "any"),
                 Port("p", n_p, False, "plant parameters, manifest order"),
                 Port("r", REFERENCE.size(n), False, "references, [offset, amplitude, omega, "
                      "phase] per link (rad, rad, rad/s, rad)"),
                 Port("d", DISTURBANCE.size(n), False, "torque disturbance, [step, t_on, sine, "
                      "omega] per joint (N m, s, N m, rad/s)"),
                 Port("theta", n_theta, False, "runtime gains (empty when baked in)"),
                 Port("hw", hardware_layout(n).size, False, "hardware inputs, hardware_layout",
                      "not nan"),
                 Port("m", METRIC_SETTINGS.size, False, "metric settings, METRIC_SETTINGS",
                      "not nan")]
        if options.reference_stream:
            ports.append(Port("r0", 3 * n, False, "reference at t = 0, [q_r, dq_r, ddq_r] "
                              "(rad, rad/s, rad/s^2)"))
        if options.exogenous or options.reference_stream:
            w = exogenous_layout(n, options.exogenous, options.reference_stream)
            ports.append(Port("w", w.size, True, "per-step " + ", ".join(w.names)))
        return cls(n, options, sample_layout(n, n_xi, options), tuple(ports))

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
        """Input names of ``init``."""
        return ("x0", "r", "theta", "hw", "m") + (("r0",) if self.options.reference_stream else ())

    @property
    def constants(self) -> tuple[str, ...]:
        """The step's inputs that stay the same over a run (all but ``z`` and per-step ones)."""
        return tuple(name for name in self.step_inputs[1:] if not self.port(name).per_step)

    @property
    def per_step(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.inputs if p.per_step)

    def checked(self, values: Mapping[str, np.ndarray]) -> dict:
        """The constant inputs in ``values`` as contiguous float arrays, each checked against
        its port's shape and :attr:`Port.values` (per-step inputs are checked chunk by chunk
        where they are read)."""
        unknown = sorted(set(values) - set(self.names))
        if unknown:
            raise ValueError(f"unknown run input(s) {unknown}; the run takes {list(self.names)}")
        out = {}
        for port in self.inputs:
            if port.per_step:
                continue
            if port.name not in values:
                raise ValueError(f"run input {port.name} ({port.meaning}) is missing")
            try:
                value = np.ascontiguousarray(values[port.name], dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{port.name} ({port.meaning}) must be numbers, got "
                                 f"{values[port.name]!r:.60}") from None
            if value.shape != (port.rows,):
                raise ValueError(f"{port.name} ({port.meaning}) must have shape ({port.rows},), "
                                 f"got {value.shape}")
            bad = {"finite": ~np.isfinite(value), "not nan": np.isnan(value),
                   "any": np.zeros(value.shape, bool)}[port.values]
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise ValueError(f"{port.name} ({port.meaning}) must be "
                                 f"{'finite' if port.values == 'finite' else 'a number'}: entry "
                                 f"{i} is {float(value[i])!r}")
            out[port.name] = value
        return out

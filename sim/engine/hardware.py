"""Actuators, sensors and sampling in the loop: a hardware profile and what it does.

A profile is a TOML file (every key optional; an absent key is the ideal of the
paper's study)::

    [actuator]
    torque_limit = [20.0, 10.0]    # N m per joint: the applied |u| is clipped to it (inf: none;
                                   # "model": the model's effort limits, e.g. a URDF's)
    max_velocity = [6.0, 6.0]      # rad/s per joint: the drive's no-load speed at the joint;
                                   # its torque falls linearly to 0 there (the DC-motor curve)
    gear_ratio = 100               # motor turns per joint turn (for a motor-side encoder)
    armature = [0.1, 0.1]          # kg m^2 per joint: the rotor's inertia through the gear,
                                   # N^2 J_m, added to the diagonal of the plant's M(q)
    [plant]
    viscous = [0.05, 0.02]         # N m s/rad per joint, added to the model's own friction
    coulomb = [0.2, 0.1]           # N m per joint
    [controller]
    period = 0.001                 # s, sample-and-hold period of the law, a multiple of dt
    delay = 1                      # control periods between the measurement and the torque
    [sensor]
    encoder_counts = 16384         # per revolution: measured angles quantised to 2 pi/counts
    encoder_side = "joint"         # "motor": on the motor shaft, 2 pi/(counts gear_ratio) at
                                   # the joint
    rate_filter_hz = 200           # rates from the measured angles: difference + low-pass

Per-joint values are lists with one number per joint (a single number means every joint).
On a prismatic joint (a URDF arm's, position in m) the actuator and friction values are in N,
N s/m and N, and the encoder, whose counts are per revolution, does not apply: its position
is read exactly (:meth:`HardwareProfile.inputs`).

What the engine does with it (``sim.engine.graph``). The drive applies the commanded torque
clipped to what it can give at the joint's speed ``dq`` (at the start of the step):
``tau_max (1 - |dq| / w_0)``, at least 0, in the direction of motion and ``tau_max``
against it, with ``tau_max = torque_limit`` and ``w_0 = max_velocity``. That is the linear
torque-speed curve of a DC motor at its supply voltage ``V`` (no-load speed
``w_0 = V / (k_e N)`` at the joint, stall torque ``N k_t V / R``), cut at the current limit;
without ``max_velocity`` it is the plain clip to ``torque_limit``. The plant is integrated by
RK4 at the step ``dt`` with the applied torque held over each step and the joint friction
``tau_f = b dq + c sign(dq)`` (``sign(0) = 0``) subtracted inside every RK4 stage. With a
``[controller]`` or ``[sensor]`` key the law becomes a sampled-data controller: at the
control instants ``t_j = j P`` (``P = period``) it reads the measurement

    q_m = h round((q + n_q) / h)                 (h = 2 pi / encoder_counts per revolute
                                                  joint, 2 pi / (encoder_counts gear_ratio)
                                                  for a motor-side encoder; exact without it)
    v_j = a v_{j-1} + (1 - a) (q_m,j - q_m,j-1) / P,   a = exp(-2 pi f_c P)
                                                 (exact dq + n_dq without a rate filter)

computes ``u_cmd,j = output(y_j, xi_j, ref(t_j))``, advances its integrator states once per
period, ``xi_{j+1} = xi_j + P integrand(y_j, xi_j, ref(t_j), u_cmd,j)``, and the drive applies
``sat(u_cmd,j-delay)`` (zero before the first command arrives) over ``[t_j, t_j+1)``. Without
a profile (or with only ``[actuator]``/``[plant]`` keys) the law is the continuous one of the
study, evaluated at every step with its states integrated by the plant's RK4.

With ``armature`` the plant's joint accelerations are those of ``M(q) + diag(J_a)``: the
model's ``f`` gives ``ddq_f`` with ``M ddq_f = tau - h``, and the plant uses
``(M + diag(J_a)) ddq = M ddq_f``. The laws do not know it: their nominal model is the model
folder's, without the rotors (a law's design sees the arm alone).

Absent, the new keys ``max_velocity``, ``gear_ratio``, ``encoder_side`` and ``armature``
change nothing:
the loop computes the same numbers, bit for bit. Every number is a runtime input of the
compiled loop (``hw`` of
:func:`~sim.engine.layout.hardware_layout`), so sweeps over limits, delays, periods or
resolutions never recompile; only the choice continuous/sampled and the capacity of the
delay line are structural.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from armctl.base.words import listing
from sim.core.checks import whole_multiple
from sim.engine.layout import LoopOptions, hardware_layout

__all__ = ["HardwareProfile", "HardwareProfileError", "load_profile", "profile_path", "KEYS",
           "PROFILES_DIR", "shipped_profiles"]

#: The profile's sections and keys.
KEYS = {"actuator": ("torque_limit", "max_velocity", "gear_ratio", "armature"),
        "plant": ("viscous", "coulomb"),
        "controller": ("period", "delay"),
        "sensor": ("encoder_counts", "encoder_side", "rate_filter_hz")}
_PER_JOINT = ("torque_limit", "viscous", "coulomb", "max_velocity", "gear_ratio", "armature")
#: Where an encoder may sit: on the joint (the output), or on the motor shaft before the gear
ENCODER_SIDES = ("joint", "motor")
#: ``torque_limit = "model"``: the model's own effort limits.
MODEL_LIMIT = "model"
#: Smallest delay line a sampled controller is compiled with (periods); a longer delay compiles
#: a longer line once.
MIN_DELAY_SLOTS = 3
#: Longest delay (control periods): the delay line is part of the compiled loop's state.
MAX_DELAY = 1000


def _shipped_profiles() -> Path:
    """The shipped profiles: installed with the package as ``sim/profiles/``, or, in a source
    checkout, the top-level ``profiles/`` (pyproject.toml maps one onto the other)."""
    here = Path(__file__).resolve().parents[1]
    installed = here / "profiles"
    return installed if installed.is_dir() else here.parent / "profiles"


#: Folder of the shipped profiles (``ideal``, ``lab_2dof``, ``strict``).
PROFILES_DIR = _shipped_profiles()


def shipped_profiles() -> list[str]:
    """Names of the shipped profiles, sorted."""
    return sorted(p.stem for p in PROFILES_DIR.glob("*.toml"))


def profile_path(text) -> Path:
    """The file of a profile given as a path, or as the bare name of a shipped profile
    (``lab_2dof`` is ``PROFILES_DIR / "lab_2dof.toml"``); a path that exists wins."""
    path = Path(text)
    if not path.exists() and len(path.parts) == 1 and path.suffix == "":
        shipped = PROFILES_DIR / f"{path}.toml"
        if shipped.is_file():
            return shipped
    return path


class HardwareProfileError(ValueError):
    """A profile that cannot be used: the message names the file, the key and what is allowed."""


@dataclass(frozen=True)
class HardwareProfile:
    """The hardware effects of one profile; None (or 0 for ``delay``) where ideal.

    Attributes
    ----------
    torque_limit : float, tuple of float or "model", optional
        Per joint (one number: every joint), N m, > 0 (inf: no limit); ``"model"`` takes the
        model's own effort limits (a URDF's ``<limit effort>``, inf where it states none).
        Absent: no limit.
    viscous, coulomb : float or tuple of float, optional
        Per joint (one number: every joint), N m s/rad and N m, >= 0.
    period : float, optional
        Control period, s, > 0.
    delay : int
        Control periods between a measurement and the torque it leads to, >= 0.
    encoder_counts : int, optional
        Encoder counts per revolution, >= 1.
    rate_filter_hz : float, optional
        Cut-off of the first-order rate filter, Hz, > 0.
    max_velocity : float or tuple of float, optional
        The drive's no-load speed at each joint, rad/s, > 0 (inf: none): its torque falls
        linearly from ``torque_limit`` at rest to 0 there, in the direction of motion.
    gear_ratio : float or tuple of float, optional
        Motor turns per joint turn, > 0; what a motor-side encoder's counts are divided by.
    encoder_side : {"joint", "motor"}, optional
        Where the encoder sits (absent: the joint). ``"motor"`` needs ``gear_ratio``.
    armature : float or tuple of float, optional
        The rotor's inertia reflected to each joint, ``N^2 J_m``, kg m^2, >= 0: added to the
        diagonal of the plant's M(q); the laws do not know it.
    source : str
        Where the profile came from (a path, or ``"ideal"``).
    """

    torque_limit: tuple | None = None
    viscous: tuple | None = None
    coulomb: tuple | None = None
    period: float | None = None
    delay: int = 0
    encoder_counts: int | None = None
    rate_filter_hz: float | None = None
    max_velocity: tuple | None = None
    gear_ratio: tuple | None = None
    encoder_side: str | None = None
    armature: tuple | None = None
    source: str = "ideal"

    def __post_init__(self):
        where = self.source
        positive = lambda v: (isinstance(v, (int, float)) and not isinstance(v, bool)  # noqa: E731
                              and v > 0 and v == v)
        for name, allowed in (("torque_limit", f"numbers > 0 (inf: no limit), or {MODEL_LIMIT!r}"),
                              ("viscous", "finite numbers >= 0"), ("coulomb", "finite numbers >= 0"),
                              ("max_velocity", "numbers of rad/s > 0 (inf: no limit)"),
                              ("gear_ratio", "finite numbers > 0"),
                              ("armature", "finite numbers of kg m^2 >= 0")):
            values = getattr(self, name)
            if values is None or (name == "torque_limit" and values == MODEL_LIMIT):
                continue
            for v in (values if isinstance(values, tuple) else (values,)):
                if name in ("torque_limit", "max_velocity"):
                    ok = positive(v)
                elif name == "gear_ratio":
                    ok = positive(v) and _number(v)
                else:
                    ok = _number(v) and v >= 0
                if not ok:
                    raise HardwareProfileError(f"{where}: {_key(name)} = {values!r} must hold "
                                               f"{allowed}, one per joint")
        if self.period is not None and not (_number(self.period) and self.period > 0):
            raise HardwareProfileError(f"{where}: controller.period = {self.period!r} must be a "
                                       "finite number of seconds > 0")
        if not (_integer(self.delay) and 0 <= self.delay <= MAX_DELAY):
            raise HardwareProfileError(f"{where}: controller.delay = {self.delay!r} must be a "
                                       f"whole number of control periods from 0 to {MAX_DELAY}")
        if self.encoder_counts is not None and not (_integer(self.encoder_counts)
                                                    and self.encoder_counts >= 1):
            raise HardwareProfileError(f"{where}: sensor.encoder_counts = {self.encoder_counts!r} "
                                       "must be a whole number >= 1")
        if self.rate_filter_hz is not None and not (_number(self.rate_filter_hz)
                                                    and self.rate_filter_hz > 0):
            raise HardwareProfileError(f"{where}: sensor.rate_filter_hz = {self.rate_filter_hz!r} "
                                       "must be a finite number > 0")
        if self.encoder_side is not None and self.encoder_side not in ENCODER_SIDES:
            raise HardwareProfileError(f"{where}: sensor.encoder_side = {self.encoder_side!r} "
                                       f"must be {listing(repr(s) for s in ENCODER_SIDES)}")
        if self.max_velocity is not None and self.torque_limit is None:
            raise HardwareProfileError(f"{where}: actuator.max_velocity needs "
                                       "actuator.torque_limit (the torque at rest, which falls "
                                       "to 0 at max_velocity)")
        if self.encoder_side == "motor" and self.gear_ratio is None:
            raise HardwareProfileError(f"{where}: sensor.encoder_side = 'motor' needs "
                                       "actuator.gear_ratio (motor turns per joint turn)")

    @property
    def sampled(self) -> bool:  # the encoder's side or gear alone change no measurement
        """Whether the law runs as a sampled-data controller (any controller or sensor key)."""
        return (self.period is not None or self.delay > 0 or self.encoder_counts is not None
                or self.rate_filter_hz is not None)

    @property
    def is_ideal(self) -> bool:
        """Whether no key acts on the loop (a gear ratio or an encoder side alone does not)."""
        return all(getattr(self, f.name) in (None, 0) for f in fields(self)
                   if f.name not in ("source", "gear_ratio", "encoder_side"))

    @property
    def acts_on_plant(self) -> bool:
        """Whether a torque limit, a speed limit or joint friction is set
        (``LoopOptions.plant_effects``)."""
        return any(getattr(self, name) is not None for name in _PER_JOINT
                   if name not in ("gear_ratio", "armature"))

    def options(self, runtime_gains: bool = False, exogenous: bool = False,
                disturbance: bool = False) -> LoopOptions:
        """The structural choices this profile needs: a sampled controller and its delay line
        for any controller or sensor key, the plant effects for any actuator or plant key."""
        slots = max(MIN_DELAY_SLOTS, self.delay) if self.sampled else 0
        return LoopOptions(runtime_gains=runtime_gains, exogenous=exogenous,
                           sampled=self.sampled, delay_slots=slots, disturbance=disturbance,
                           plant_effects=self.acts_on_plant,
                           armature=self.armature is not None)

    def check(self, n: int, dt: float) -> None:
        """Raise :class:`HardwareProfileError` unless the profile fits ``n`` joints and step ``dt``."""
        for name in _PER_JOINT:
            values = getattr(self, name)
            if isinstance(values, tuple) and len(values) != n:
                raise HardwareProfileError(f"{self.source}: {_key(name)} has {len(values)} "
                                           f"entries; the model has {n} joints (give {n} numbers, "
                                           "or one for every joint)")
        if self.period is not None:
            if whole_multiple(self.period, dt) is None:
                raise HardwareProfileError(f"{self.source}: controller.period = {self.period!r} s "
                                           f"must be a whole multiple of the step dt = {dt!r} s")

    def check_run(self, duration: float, dt: float) -> None:
        """Raise :class:`HardwareProfileError` unless the profile leaves the run of
        ``duration`` s at step ``dt`` something to do: a control period no longer than the
        run, and a delay that lets the first torque arrive before it ends (the drive applies
        nothing before ``delay`` periods have passed)."""
        period = dt if self.period is None else self.period
        if self.period is not None and self.period > duration:
            raise HardwareProfileError(f"{self.source}: controller.period = {self.period!r} s is "
                                       f"longer than the run ({duration!r} s); the law would "
                                       "never be sampled again")
        if self.delay and self.delay * period >= duration:
            raise HardwareProfileError(
                f"{self.source}: controller.delay = {self.delay} periods of {period!r} s "
                f"= {self.delay * period:.6g} s; the run lasts {duration!r} s, so no torque "
                "would reach the arm (give a delay shorter than the run)")

    def period_steps(self, dt: float) -> int:
        """The control period in steps (1 without a ``period``)."""
        return 1 if self.period is None else int(round(self.period / dt))

    @property
    def uses_model_limits(self) -> bool:
        """Whether ``torque_limit = "model"`` (the model's effort limits are needed)."""
        return self.torque_limit == MODEL_LIMIT

    def torque_limits(self, n: int, effort_limit=None) -> np.ndarray:
        """The limit on ``|u_i|`` per joint, shape (n,), N m (inf: none). ``effort_limit``
        (n,) is the model's own, which ``torque_limit = "model"`` takes."""
        if self.torque_limit is None:
            return np.full(n, math.inf)
        if self.uses_model_limits:
            if effort_limit is None:
                raise HardwareProfileError(f"{self.source}: actuator.torque_limit = "
                                           f"{MODEL_LIMIT!r} needs the model's effort limits")
            return np.asarray(effort_limit, dtype=float).reshape(n)
        return np.broadcast_to(np.asarray(self.torque_limit, dtype=float), (n,)).copy()

    def inputs(self, n: int, dt: float, effort_limit=None, position_units=None) -> np.ndarray:
        """The runtime vector ``hw`` (:func:`~sim.engine.layout.hardware_layout`); see
        :meth:`torque_limits` for ``effort_limit``. The encoder's counts are per revolution:
        with ``position_units`` (n,) given, a joint whose position is not in ``"rad"`` (a
        prismatic joint, in m) is read exactly."""
        self.check(n, dt)
        layout = hardware_layout(n)
        hw = np.zeros(layout.size)
        hw[layout.slice("torque_limit")] = self.torque_limits(n, effort_limit)
        hw[layout.slice("viscous")] = 0.0 if self.viscous is None else self.viscous
        hw[layout.slice("coulomb")] = 0.0 if self.coulomb is None else self.coulomb
        steps = self.period_steps(dt)
        hw[layout.slice("period_steps")] = steps
        hw[layout.slice("delay")] = self.delay
        step = 0.0 if self.encoder_counts is None else 2 * math.pi / self.encoder_counts
        revolute = np.ones(n) if position_units is None else \
            np.array([u == "rad" for u in position_units], dtype=float)
        if self.encoder_side == "motor":  # counts on the motor shaft, N of its turns per joint turn
            step = step / np.broadcast_to(np.asarray(self.gear_ratio, dtype=float), (n,))
        hw[layout.slice("resolution")] = step * revolute
        hw[layout.slice("max_velocity")] = (math.inf if self.max_velocity is None
                                            else self.max_velocity)
        hw[layout.slice("armature")] = 0.0 if self.armature is None else self.armature
        hw[layout.slice("rate_alpha")] = (-1.0 if self.rate_filter_hz is None
                                          else math.exp(-2 * math.pi * self.rate_filter_hz
                                                        * steps * dt))
        return hw

    def as_dict(self) -> dict:
        """The profile as TOML-shaped sections (only the keys it sets)."""
        out: dict = {}
        for section, keys in KEYS.items():
            for key in keys:
                value = getattr(self, key)
                if value is not None and not (key == "delay" and value == 0):
                    out.setdefault(section, {})[key] = list(value) if isinstance(value, tuple) else value
        return out


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _integer(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _key(name: str) -> str:
    return next(f"{section}.{name}" for section, keys in KEYS.items() if name in keys)


def load_profile(path: Path | str) -> HardwareProfile:
    """Read and validate a profile (see the module docstring).

    ``path`` is a TOML file or the name of a shipped profile (:func:`profile_path`).

    Every section and key is checked against :data:`KEYS`; per-joint lists become tuples, a
    single number stays a number (every joint). :meth:`HardwareProfile.check` then fits the
    profile to a model and step.

    Raises
    ------
    HardwareProfileError
        The file is missing or not TOML, or a section, key or value is not allowed; the
        message names the file and the key as written.
    """
    from armctl.base.bounded import BoundedReadError, read_toml

    path = profile_path(path)
    try:
        data = read_toml(path)
    except BoundedReadError as err:
        raise HardwareProfileError(f"{err} (a hardware profile)") from None
    except OSError as err:
        raise HardwareProfileError(f"{path}: cannot read the hardware profile "
                                   f"({err.strerror or err}); give a TOML file or a shipped "
                                   f"profile: {', '.join(shipped_profiles())}") from None
    except (tomllib.TOMLDecodeError, ValueError) as err:  # ValueError: a 5,000-digit number
        raise HardwareProfileError(f"{path}: not a valid TOML file ({err})") from None
    _check_integers(path, data)
    values: dict = {}
    for section, table in data.items():
        if section not in KEYS:
            raise HardwareProfileError(f"{path}: unknown section [{section}]; choose from "
                                       f"{listing('[' + s + ']' for s in KEYS)}")
        if not isinstance(table, dict):
            raise HardwareProfileError(f"{path}: {section} must be a [{section}] table")
        for key, value in table.items():
            if key not in KEYS[section]:
                raise HardwareProfileError(f"{path}: unknown key {section}.{key}; [{section}] "
                                           f"takes {listing(KEYS[section], 'and')}")
            values[key] = _per_joint(path, section, key, value) if key in _PER_JOINT else value
    return HardwareProfile(**values, source=str(path))


#: Largest integer a profile may hold (every value becomes a float, exact up to 2**53).
MAX_INTEGER = 2**53


def _check_integers(path: Path, data: dict) -> None:
    """Refuse an integer beyond :data:`MAX_INTEGER` anywhere in the profile, naming its key
    (a float cannot hold it, and ``float(10**400)`` overflows)."""
    for section, table in data.items():
        entries = table.items() if isinstance(table, dict) else [("", table)]
        for key, value in entries:
            for v in (value if isinstance(value, list) else [value]):
                if isinstance(v, int) and not isinstance(v, bool) and abs(v) > MAX_INTEGER:
                    digits = len(str(abs(v)))
                    raise HardwareProfileError(f"{path}: {section}.{key} holds a {digits}-digit "
                                               f"integer; at most 2**53 = {MAX_INTEGER}")


def _per_joint(path, section, key, value):
    if key == "torque_limit" and value == MODEL_LIMIT:
        return value
    if isinstance(value, list):
        if not value or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                for v in value):
            raise HardwareProfileError(f"{path}: {section}.{key} = {value!r} must be a list of "
                                       "finite numbers, one per joint")
        return tuple(float(v) for v in value)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    also = f", or {MODEL_LIMIT!r} (the model's effort limits)" if key == "torque_limit" else ""
    raise HardwareProfileError(f"{path}: {section}.{key} = {value!r} must be a number or a list "
                               f"of numbers, one per joint{also}")

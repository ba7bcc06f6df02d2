"""Load a generated arm model (``generated/<name>/`` or any generated folder) as
NumPy-friendly functions.

State ``x = [q1..qn, dq1..dqn]`` in rad and rad/s (m and m/s for prismatic joints),
input ``u = [tau1..taun]`` in N m (N), parameters ``p`` as listed in the model's
manifest (for ``arm2``: ``[m1, m2, l1, l2, mp, g]`` in kg, m, kg, m/s^2; for a URDF
model ``[s1..sn, mp, g, b1..bn, fc1..fcn, ia1..ian]``, see docs/derivation.md).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armctl.base.words import listing
from sim.core.manifest import (
    ManifestError,
    ModelNotGeneratedError,
    StaleModelError,
    check_signature,
    read_manifest,
)

__all__ = ["Model", "JointLimits", "load_model", "model_folder", "ModelNotGeneratedError", "StaleModelError",
           "ManifestError", "GENERATED_DIR"]


def _committed_models() -> Path:
    """The committed models: installed with the package as ``sim/generated/``, or, in a
    source checkout, the top-level ``generated/`` (pyproject.toml maps one onto the other)."""
    sim = Path(__file__).resolve().parent.parent
    installed = sim / "generated"
    return installed if installed.is_dir() else sim.parent / "generated"


#: Folder holding the committed models (read-only once installed: derive writes elsewhere).
GENERATED_DIR = _committed_models()


def _parameter_vector(manifest: dict, params, what: str = "parameter vector") -> np.ndarray:
    """The parameter vector of ``params`` (None, overrides by name, or a full vector),
    each entry finite and > 0 (>= 0 where the manifest says ``allow_zero``)."""
    specs = manifest["parameters"]
    names = [s["name"] for s in specs]
    values = {s["name"]: float(s["default"]) for s in specs}
    if params is None:
        pass
    elif isinstance(params, Mapping):
        unknown = sorted(set(params) - set(names))
        if unknown:
            raise ValueError(f"unknown parameter(s) {listing(unknown, 'and')}; choose from "
                             f"{listing(names)}")
        values.update({k: float(v) for k, v in params.items()})
    else:
        arr = np.asarray(params, dtype=float).ravel()
        if arr.shape != (len(names),):
            units = ", ".join(s["unit"] for s in specs)
            raise ValueError(f"{what} must have shape ({len(names)},): {names} ({units}), "
                             f"got shape {np.shape(params)}")
        values = dict(zip(names, arr.tolist()))
    for spec in specs:
        value = values[spec["name"]]
        allow_zero = bool(spec["allow_zero"])
        if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
            bound = ">= 0" if allow_zero else "> 0"
            prefix = "" if what == "parameter vector" else f"{what}: "
            raise ValueError(f"{prefix}parameter {spec['name']} = {value!r} {spec['unit']} "
                             f"({spec['kind']}) must be finite and {bound}")
    return np.array([values[n] for n in names])


@dataclass(frozen=True)
class JointLimits:
    """Per joint limits from the URDF, base to tip, shape (n,) each; ``inf`` (or ``-inf``
    for ``lower``) where the model states none (the planar arms state none).

    Attributes
    ----------
    effort : ndarray
        Largest |u_i| (N m, or N for a prismatic joint).
    velocity : ndarray
        Largest |dq_i| (rad/s, or m/s).
    lower, upper : ndarray
        Position range of q_i (rad, or m).
    units : dict
        ``{"effort": [...], "velocity": [...], "position": [...]}``, a unit per joint.
    """

    effort: np.ndarray
    velocity: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    units: dict


def _limits(manifest: dict, n: int) -> JointLimits:
    joints = manifest.get("joints", [{} for _ in range(n)])

    def column(key: str, absent: float) -> np.ndarray:
        values = [j.get("limit", {}).get(key) for j in joints]
        return np.array([absent if v is None else float(v) for v in values])

    # a generated manifest always has the units (sim.core.manifest); a hand-built model's
    # manifest may not, and then its joints are revolute
    position = manifest.get("state_units", ["rad"] * n)[:n]
    return JointLimits(effort=column("effort", math.inf), velocity=column("velocity", math.inf),
                       lower=column("lower", -math.inf), upper=column("upper", math.inf),
                       units={"effort": list(manifest.get("input_units", ["N m"] * n)),
                              "velocity": [f"{u}/s" for u in position],
                              "position": list(position)})


@dataclass(frozen=True)
class Model:
    """A loaded arm: CasADi Functions plus the parameter vector they are evaluated at.

    All methods take and return NumPy arrays; vectors are 1-D.

    Attributes
    ----------
    name : str
        Model folder name, e.g. ``"arm2"``.
    n : int
        Number of links (joints).
    p : numpy.ndarray (len(parameter_names),)
        Parameter values used by the methods.
    functions : dict of casadi.Function
        ``M, C, V, G, f, A, B, energy, points`` with inputs named as in the manifest.
    manifest : dict
        The parsed ``manifest.json``.
    """

    name: str
    n: int
    p: np.ndarray
    functions: dict
    manifest: dict = field(repr=False)

    @property
    def parameter_names(self) -> list[str]:
        """Names of the entries of :attr:`p`, in order."""
        return [s["name"] for s in self.manifest["parameters"]]

    @property
    def parameter_kinds(self) -> list[str]:
        """What each entry of :attr:`p` is: ``"mass"``, ``"length"``, ``"payload"``,
        ``"gravity"``; for URDF models also ``"mass_scale"``, ``"viscous"``, ``"coulomb"``."""
        return [s["kind"] for s in self.manifest["parameters"]]

    @property
    def joint_names(self) -> list[str]:
        """Joint names, base to tip (the URDF's; ``joint1..n`` for the planar arms)."""
        return list(self.manifest.get("joint_names", [f"joint{i}" for i in range(1, self.n + 1)]))

    @property
    def is_paper_arm(self) -> bool:
        """Whether this is one of the paper's planar arms (``arm2``, its gravity conventions,
        and the n-link ``arm3``: the planar pipeline's models, whose manifests say where
        ``q1 = 0`` lies), on which the studies default to the paper's laws, designs and
        cases; a URDF arm takes the per-arm ones."""
        return "q1_zero" in self.manifest

    @property
    def limits(self) -> JointLimits:
        """Effort, velocity and position limits per joint (:class:`JointLimits`)."""
        return _limits(self.manifest, self.n)

    def with_parameters(self, params) -> "Model":
        """A copy evaluated at other parameters (mapping of overrides or full vector)."""
        if isinstance(params, Mapping):
            params = {**dict(zip(self.parameter_names, self.p.tolist())), **params}
        return Model(self.name, self.n, _parameter_vector(self.manifest, params),
                     self.functions, self.manifest)

    def checked_parameters(self, p, what: str = "p") -> np.ndarray:
        """``p``, a full parameter vector in manifest order, checked as ``load_model(params=)``
        checks one (shape, finite, > 0 or >= 0 as the manifest says); errors name ``what``."""
        if "parameters" in self.manifest:
            return _parameter_vector(self.manifest, p, what)
        arr = np.asarray(p, dtype=float).ravel()  # a hand-built model: shape and finiteness
        if arr.shape != self.p.shape or not np.isfinite(arr).all():
            raise ValueError(f"{what} must be {self.p.size} finite numbers, got {np.shape(p)}")
        return arr

    def _vec(self, value, size: int, what: str) -> np.ndarray:
        arr = np.asarray(value, dtype=float).ravel()
        if arr.shape != (size,):
            raise ValueError(f"{what} must have {size} entries, got shape {np.shape(value)}")
        return arr

    def _call(self, key: str, *args) -> np.ndarray:
        return np.asarray(self.functions[key](*args, self.p))

    def M(self, q) -> np.ndarray:
        """Inertia matrix M(q), shape (n, n), kg m^2."""
        return self._call("M", self._vec(q, self.n, "q"))

    def C(self, q, dq) -> np.ndarray:
        """Coriolis matrix C(q, dq) with V = C dq, shape (n, n)."""
        return self._call("C", self._vec(q, self.n, "q"), self._vec(dq, self.n, "dq"))

    def V(self, q, dq) -> np.ndarray:
        """Coriolis/centripetal torque V(q, dq), shape (n,), N m."""
        return self._call("V", self._vec(q, self.n, "q"), self._vec(dq, self.n, "dq")).ravel()

    def G(self, q) -> np.ndarray:
        """Gravity torque G(q), shape (n,), N m."""
        return self._call("G", self._vec(q, self.n, "q")).ravel()

    def friction(self, dq) -> np.ndarray:
        """Joint friction ``b . dq + fc . sign(dq)``, shape (n,), N m; zero for a model
        without friction parameters (the planar arms)."""
        dq = self._vec(dq, self.n, "dq")
        if "friction" not in self.functions:
            return np.zeros(self.n)
        return self._call("friction", dq).ravel()

    def f(self, x, u) -> np.ndarray:
        """State derivative [dq; M^-1 (u - V - G - friction)], shape (2n,)."""
        return self._call("f", self._vec(x, 2 * self.n, "x"), self._vec(u, self.n, "u")).ravel()

    def A(self, x, u) -> np.ndarray:
        """Exact Jacobian df/dx at (x, u), shape (2n, 2n)."""
        return self._call("A", self._vec(x, 2 * self.n, "x"), self._vec(u, self.n, "u"))

    def B(self, x, u) -> np.ndarray:
        """Exact Jacobian df/du at (x, u), shape (2n, n)."""
        return self._call("B", self._vec(x, 2 * self.n, "x"), self._vec(u, self.n, "u"))

    def points(self, q) -> np.ndarray:
        """World coordinates (m) of the drawn chain, shape (3, n+1): the base joint's
        origin (0, 0, 0), each following joint, the tip (planar arms: the x-y plane,
        gravity along -y)."""
        if "points" not in self.functions:
            raise ModelNotGeneratedError(f"model {self.name} has no points function (an older "
                                         "derive wrote it): derive it again")
        return self._call("points", self._vec(q, self.n, "q"))

    def energy(self, x) -> tuple[float, float]:
        """Kinetic and potential energy (J) at state x."""
        T, P = self.functions["energy"](self._vec(x, 2 * self.n, "x"), self.p)
        return float(T), float(P)


def _is_path(name, root) -> bool:
    """Whether ``name`` is a folder path (a Path, or text holding a separator or starting
    with '.') rather than a model name under ``root``."""
    text = str(name)
    return root is None and (isinstance(name, Path) or "/" in text or "\\" in text
                             or text.startswith("."))


def _folder(name, root) -> Path:
    """A name under ``root`` (default ``generated/``), or a path to a generated folder; a bare
    name that is no model under the default root but a model folder in the current folder is
    that folder (``armctl derive --out mymodel`` then ``--model mymodel``)."""
    if _is_path(name, root):
        return Path(name)
    folder = Path(root if root is not None else GENERATED_DIR) / str(name)
    here = Path(str(name))
    if root is None and not (folder / "manifest.json").is_file() and (here / "manifest.json").is_file():
        return here
    return folder


#: How to make a model folder, in words that work for an installed armctl
DERIVE_HINT = ("derive one with `armctl derive --urdf FILE --out DIR` (or `armctl derive --links N "
               "--out DIR`) and give `--model DIR`; `make derive` rebuilds the committed models in "
               "a checkout")


def model_folder(name, root: Path | None = None) -> Path:
    """The folder :func:`load_model` reads for ``name`` (a model name or a folder path)."""
    return _folder(name, root)


def load_model(name="arm2", params=None, root: Path | None = None) -> Model:
    """Load a generated model after checking its manifest whole and every file against it.

    Parameters
    ----------
    name : str or path
        A model under ``root``: ``"arm2"`` (the paper's arm), ``"arm3"``, ``"arm2_hanging"``
        and ``"arm2_upright"`` (q1 from the downward or upward vertical), or a name given to
        ``python -m derive --urdf FILE --name NAME``; or the path of a generated folder
        (anything holding a ``/``, or a :class:`~pathlib.Path`). A bare name that is no
        model under the default root but a model folder in the current folder is that
        folder.
    params : mapping or array_like, optional
        Parameter overrides by name, or a full vector in manifest order. Every
        parameter must be finite and positive; those the manifest marks ``allow_zero``
        (the payload ``mp``, gravity ``g``) may be 0.
    root : path, optional
        Folder holding the models (default :data:`GENERATED_DIR`: the committed models).

    Raises
    ------
    ModelNotGeneratedError
        The folder, its manifest or a listed file is missing.
    StaleModelError
        A file's SHA-256 differs from the manifest's (names the file).
    ManifestError
        The manifest is not a generated model's (its JSON, keys, types, or a file in the
        folder it does not list; see :mod:`sim.core.manifest`). A ValueError.
    ValueError
        A parameter is unknown, non-finite or out of range.

    Examples
    --------
    >>> model = load_model("arm2")
    >>> model.n, model.parameter_names
    (2, ['m1', 'm2', 'l1', 'l2', 'mp', 'g'])
    >>> model.G([0.0, 0.0]).round(4)     # both links horizontal: N m per joint
    array([17.1675,  4.905 ])
    >>> load_model("arm2", params={"mp": 0.5}).p.tolist()   # [m1, m2, l1, l2, mp, g]
    [1.0, 2.0, 0.5, 0.5, 0.5, 9.81]
    """
    folder = _folder(name, root)
    if not (folder / "manifest.json").is_file() and not _is_path(name, root):
        base = Path(root if root is not None else GENERATED_DIR)
        there = sorted(p.parent.name for p in base.glob("*/manifest.json")) if base.is_dir() else []
        where = f"{base}" + (" or the current folder" if root is None else "")
        raise ModelNotGeneratedError(
            f"no generated model named {str(name)!r} in {where} (the committed ones: "
            f"{', '.join(there) or 'none'}); {DERIVE_HINT}")
    return _load_consistent(folder, params)


#: Attempts, and seconds between them, at reading a folder that a derive is replacing.
_ATTEMPTS, _PAUSE = 50, 0.02


def _identity(folder: Path) -> tuple | None:
    """The folder's (device, inode, change time), which a derive's swap changes (the time too,
    as a removed folder's inode may be reused at once); None while it is absent."""
    try:
        info = folder.stat()
    except OSError:
        return None
    return info.st_dev, info.st_ino, info.st_ctime_ns


def _being_replaced(folder: Path) -> bool:
    """Whether a derive is swapping ``folder`` (its ``.old-`` or ``.tmp-`` sibling is there)."""
    folder = folder.absolute()
    return any(folder.parent.glob(f".{folder.name}.old-*")) or \
        any(folder.parent.glob(f".{folder.name}.tmp-*"))


def _load_consistent(folder: Path, params) -> "Model":
    """:func:`_load` of one version of ``folder``: a read that a derive's swap cut short, or
    that saw the folder replaced meanwhile, is tried again (the swap takes milliseconds)."""
    import time

    for attempt in range(_ATTEMPTS):
        before = _identity(folder)
        try:
            model = _load(folder)
        except (OSError, ManifestError, StaleModelError):
            changed = _identity(folder) != before or _being_replaced(folder)
            if not changed or attempt == _ATTEMPTS - 1:
                raise  # the folder did not change (or never settled): the problem is real
        else:
            if _identity(folder) == before:
                return Model(name=model.name, n=model.n, p=_parameter_vector(model.manifest, params),
                             functions=model.functions, manifest=model.manifest)
        time.sleep(_PAUSE)
    raise ModelNotGeneratedError(f"{folder} was replaced {_ATTEMPTS} times while it was being "
                                 "read (a derive writing it?); load it once the derive has ended")


def _load(folder: Path) -> "Model":
    """The model of ``folder`` at its default parameters, checked whole (:func:`load_model`)."""
    manifest = read_manifest(folder)
    from armctl.base.npz import (  # on first load, so that tools that only
        NpzError,
        read_npz,
    )
    from armctl.base.tape import (  # parse arguments stay fast
        TAPE_KEYS,
        TapeError,
        function_from_tape,
    )

    tapes_path = folder / manifest["tapes"]
    try:
        arrays = read_npz(tapes_path)
    except NpzError as err:
        raise ManifestError(f"{err}; derive the model again") from None
    functions = {}
    for key, spec in manifest["functions"].items():
        tape = {part: arrays[f"{key}.{part}"] for part in TAPE_KEYS if f"{key}.{part}" in arrays}
        try:
            functions[key] = function_from_tape(
                key, tape, [port["name"] for port in spec["inputs"]],
                [port["name"] for port in spec["outputs"]], where=f"{tapes_path} ({key})")
        except TapeError as err:
            raise ManifestError(f"{err}; derive the model again") from None
        check_signature(folder / "manifest.json", key, functions[key], spec)
    return Model(name=manifest["model"], n=manifest["links"], p=_parameter_vector(manifest, None),
                 functions=functions, manifest=manifest)

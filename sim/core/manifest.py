"""The manifest of a generated model folder, read and checked whole before anything loads.

``python -m derive`` writes ``manifest.json`` beside ``tapes.npz`` (the functions as plain
arrays, what :mod:`sim.core.model` loads), the ``.casadi`` files and the C source
(:mod:`derive.artifacts`). :func:`read_manifest` checks, in this order:

1. the file is a JSON object holding every key the loader reads, each of its type
   (:data:`REQUIRED`, :data:`OPTIONAL`), with ``links`` >= 1, 2n state names and units, n
   input names and units, n joints, named parameters with finite defaults, and the
   functions :data:`REQUIRED_FUNCTIONS`;
2. the folder holds exactly the files the manifest lists (``files``, plus the manifest):
   every function's file and the C source are listed, every listed file is there, and
   every file there is listed;
3. every listed file has the SHA-256 the manifest records.

A problem of the manifest itself (1, and the lists of 2) is a :class:`ManifestError`
naming the manifest and what is wrong; a missing file a :class:`ModelNotGeneratedError`;
a changed file a :class:`StaleModelError`. All messages are one line.
"""
from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

__all__ = ["MANIFEST_NAME", "MAX_MANIFEST", "REQUIRED", "OPTIONAL", "REQUIRED_FUNCTIONS", "ManifestError",
           "ModelNotGeneratedError", "StaleModelError", "read_manifest", "check_signature"]

MANIFEST_NAME = "manifest.json"
#: Largest manifest read (bytes): a 50-joint chain's is about 100 kB.
MAX_MANIFEST = 16 << 20


class ModelNotGeneratedError(FileNotFoundError):
    """The model folder, its manifest or a file it lists is missing."""


class StaleModelError(RuntimeError):
    """A generated file does not match the hash its manifest records."""


class ManifestError(ValueError):
    """A manifest that is not the record of a generated model (wrong JSON, keys, types or
    file list)."""


_NUMBER = (int, float)
#: Top-level keys every manifest has, and their JSON types.
REQUIRED = {"model": str, "links": int, "files": dict, "functions": dict, "parameters": list,
            "state": list, "state_units": list, "input": list, "input_units": list,
            "c_source": str, "tapes": str}
#: Keys some manifests have (URDF models, older planar ones), and their types.
OPTIONAL = {"description": str, "q1_zero": str, "source_sha256": str, "tools": dict,
            "source": dict, "joint_names": list, "joints": list, "points": str,
            "regressor": dict, "identification": dict}
_PARAMETER = {"name": str, "default": _NUMBER, "unit": str, "kind": str, "allow_zero": bool}
_FUNCTION = {"file": str, "inputs": list, "outputs": list}
#: Functions :class:`sim.core.model.Model` evaluates (``points`` and ``friction`` are optional).
REQUIRED_FUNCTIONS = ("M", "C", "V", "G", "f", "A", "B", "energy")
_LIMITS = ("effort", "velocity", "lower", "upper")


def _is(value, kind) -> bool:
    """JSON type check; a bool is not a number here (JSON keeps them apart)."""
    if isinstance(value, bool):
        return kind is bool or (isinstance(kind, tuple) and bool in kind)
    return isinstance(value, kind)


def _json_type(value) -> str:
    """The JSON name of a parsed value's type."""
    return {dict: "an object", list: "a list", str: "a string", bool: "true or false",
            type(None): "null", int: "a number", float: "a number"}.get(type(value), "other")


def _type_name(kind) -> str:
    names = {str: "a string", int: "a whole number", dict: "an object", list: "a list",
             bool: "true or false", _NUMBER: "a number"}
    return names[kind]


class _Checker:
    """Raises :class:`ManifestError` with the manifest's path in front of each problem."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, problem: str):
        raise ManifestError(f"{self.path}: {problem}; {_again(self.path.parent)}")

    def fields(self, record, schema: dict, where: str, optional: dict | None = None) -> None:
        if not isinstance(record, dict):
            self.fail(f"{where} must be a JSON object, got {_json_type(record)}")
        missing = [key for key in schema if key not in record]
        if missing:
            self.fail(f"{where} has no {', '.join(repr(k) for k in missing)}")
        for key, kind in {**schema, **(optional or {})}.items():
            if key in record and not _is(record[key], kind):
                self.fail(f"{where}[{key!r}] must be {_type_name(kind)}, got "
                          f"{json.dumps(record[key])[:40]}")

    def strings(self, values: list, count: int, where: str) -> None:
        if len(values) != count or not all(isinstance(v, str) for v in values):
            self.fail(f"{where} must list {count} names, got {json.dumps(values)[:60]}")


def _check_schema(check: _Checker, manifest) -> None:
    check.fields(manifest, REQUIRED, "the manifest", OPTIONAL)
    n = manifest["links"]
    if n < 1:
        check.fail(f"links = {n} must be >= 1")
    for key, count in (("state", 2 * n), ("state_units", 2 * n), ("input", n),
                       ("input_units", n)):
        check.strings(manifest[key], count, key)
    if "joint_names" in manifest:
        check.strings(manifest["joint_names"], n, "joint_names")
    for i, joint in enumerate(manifest.get("joints", [{}] * n)):
        check.fields(joint, {}, f"joints[{i}]", {"limit": dict})
        for key, value in joint.get("limit", {}).items():
            if key in _LIMITS and value is not None and not _is(value, _NUMBER):
                check.fail(f"joints[{i}]['limit'][{key!r}] must be a number or null")
    if len(manifest.get("joints", [{}] * n)) != n:
        check.fail(f"joints must hold {n} entries")
    names = []
    for i, spec in enumerate(manifest["parameters"]):
        check.fields(spec, _PARAMETER, f"parameters[{i}]")
        if not math.isfinite(spec["default"]):
            check.fail(f"parameters[{i}] ({spec['name']}) has a non-finite default")
        names.append(spec["name"])
    if len(set(names)) != len(names) or not names:
        check.fail(f"parameters must have distinct names, got {names}")
    for key in REQUIRED_FUNCTIONS:
        if key not in manifest["functions"]:
            check.fail(f"functions has no {key!r} (needs {list(REQUIRED_FUNCTIONS)})")
    for key, spec in manifest["functions"].items():
        check.fields(spec, _FUNCTION, f"functions[{key!r}]")
    for key, digest in manifest["files"].items():
        if not (isinstance(digest, str) and len(digest) == 64
                and all(c in "0123456789abcdef" for c in digest)):
            check.fail(f"files[{key!r}] must be a SHA-256 in hex, got {json.dumps(digest)[:70]}")


def _check_listing(check: _Checker, folder: Path, manifest: dict) -> None:
    files = manifest["files"]
    needed = {spec["file"]: f"functions[{key!r}]" for key, spec in manifest["functions"].items()}
    needed[manifest["c_source"]] = "c_source"
    needed[manifest["tapes"]] = "tapes"
    for name, where in sorted(needed.items()):
        if name not in files:
            check.fail(f"{where} names {name}, which files does not list (so nothing vouches "
                       "for it)")
    for name in sorted(files):
        if Path(name).name != name or name in ("", ".", "..", MANIFEST_NAME):
            check.fail(f"files lists {name!r}, which is not a file name of the folder")
        if not (folder / name).is_file():
            raise ModelNotGeneratedError(f"{folder / name} is missing (listed by "
                                         f"{check.path}); {_again(folder)}")
    extra = sorted(p.name for p in folder.iterdir() if p.name not in files
                   and p.name != MANIFEST_NAME)
    if extra:
        check.fail(f"the folder holds {extra[0]}, which files does not list"
                   + (f" (and {len(extra) - 1} more)" if len(extra) > 1 else ""))


def _again(folder: Path) -> str:
    """How to derive ``folder`` again, in words that work for an installed armctl."""
    return (f"derive the model again (`armctl derive ... --out {folder}` with the options that "
            "made it; `make derive` for the committed models in a checkout)")


def _check_hashes(folder: Path, manifest: dict, path: Path) -> None:
    for name, expected in sorted(manifest["files"].items()):
        actual = hashlib.sha256((folder / name).read_bytes()).hexdigest()
        if actual != expected:
            raise StaleModelError(f"{folder / name} does not match {path} (sha256 "
                                  f"{actual[:12]} != {expected[:12]}); {_again(folder)}")


def read_manifest(folder: Path) -> dict:
    """The checked manifest of the generated model ``folder`` (see the module docstring).

    Raises
    ------
    ModelNotGeneratedError
        No manifest, or a file it lists is missing.
    ManifestError
        The manifest is not valid JSON, lacks a key, has one of the wrong type, or its file
        list does not match the folder.
    StaleModelError
        A file's SHA-256 differs from the manifest's (names the file).
    """
    folder = Path(folder)
    path = folder / MANIFEST_NAME
    if not path.is_file():
        raise ModelNotGeneratedError(
            f"no generated model at {folder} (missing {MANIFEST_NAME}); derive one there with "
            f"`armctl derive --urdf FILE --out {folder}` (or `armctl derive --links N --out "
            f"{folder}`)")
    from armctl.base.bounded import MAX_DEPTH, BoundedReadError, read_json

    check = _Checker(path)
    try:
        manifest = read_json(path, limit=MAX_MANIFEST, depth=MAX_DEPTH)
    except OSError as err:
        check.fail(f"cannot be read ({err.strerror or err})")
    except BoundedReadError as err:  # too large, too deep, not UTF-8 or not JSON
        check.fail("is " + str(err).removeprefix(f"{path}: "))
    _check_schema(check, manifest)
    _check_listing(check, folder, manifest)
    _check_hashes(folder, manifest, path)
    return manifest


def check_signature(manifest_path: Path, key: str, function, spec: dict) -> None:
    """Raise :class:`ManifestError` unless the loaded CasADi ``function`` has the inputs and
    outputs (names and shapes) that ``spec``, its entry in the manifest, records."""
    def ports(count, name, sparsity):
        return [{"name": name(i), "shape": list(sparsity(i).shape)} for i in range(count)]

    actual = {"inputs": ports(function.n_in(), function.name_in, function.sparsity_in),
              "outputs": ports(function.n_out(), function.name_out, function.sparsity_out)}
    for side in ("inputs", "outputs"):
        if spec[side] != actual[side]:
            _Checker(manifest_path).fail(
                f"functions[{key!r}] records {side} {json.dumps(spec[side])[:80]} but "
                f"{spec['file']} has {json.dumps(actual[side])[:80]}")

"""Write a generated model folder: ``tapes.npz``, ``.casadi`` files, one C source, ``manifest.json``.

``tapes.npz`` holds every function as its tape (:mod:`armctl.base.tape`: plain arrays,
members ``<function>.<array>``); it is what :mod:`sim` loads, rebuilding each function from
arithmetic only. The ``.casadi`` files are the same functions in CasADi's own format, for
users of CasADi; armctl never loads them (a CasADi file can name a shared library).

The folder is built in a sibling temporary folder ``.<name>.tmp-<pid>-<random>`` and swapped
in by renames when complete, so a failed or interrupted run leaves either the old model or
the new one, never a partial or mixed folder (a killed run's temporary folder is removed by
the next one). An existing ``out_dir`` is replaced only if it holds a generated model and
nothing else (:func:`check_output_folder`, before the derivation and again at the swap, once
the old folder is renamed aside): its manifest must be a generated model's and record the
SHA-256 of every other file in it, so a foreign ``manifest.json`` or a changed file is never
taken for ours; nothing else is ever removed. The folder helpers are :mod:`armctl.base.output_folder`'s, which
the study's ``--out`` folders use too.
"""
from __future__ import annotations

import hashlib
import json
import platform
import re
import shutil
from pathlib import Path

import casadi as ca
import sympy as sp

from armctl.base.interrupts import raise_if_interrupted
from armctl.base.leftovers import leftover_name, lock_folder, make_temporary, release
from armctl.base.npz import write_npz
from armctl.base.output_folder import (
    name_problem,
    placement_problem,
    remove_leftovers,
    signals_held,
    writable_parent,
)
from armctl.base.tape import TAPE_KEYS, tape_of

__all__ = ["MANIFEST_NAME", "OutputFolderError", "check_output_folder", "source_sha256",
           "source_files", "SOURCE_PACKAGES", "write_folder", "c_identifier"]

MANIFEST_NAME = "manifest.json"
TAPES_NAME = "tapes.npz"
DERIVE_DIR = Path(__file__).resolve().parent.parent
#: The sub-packages of ``derive`` that shape the generated files: the derivation pipelines and
#: the code generation. :func:`source_sha256` hashes every module under them.
SOURCE_PACKAGES = ("chain", "codegen", "planar")


class OutputFolderError(ValueError):
    """The output folder exists and holds something other than a generated model."""


def source_files(root: Path = DERIVE_DIR) -> list[Path]:
    """The files :func:`source_sha256` hashes, in its order: every ``*.py`` file under
    ``root/chain/``, ``root/codegen/`` and ``root/planar/`` (:data:`SOURCE_PACKAGES`), at any
    depth, sorted by its path relative to ``root``."""
    found = [path for package in SOURCE_PACKAGES for path in (root / package).rglob("*.py")]
    return sorted(found, key=lambda path: path.relative_to(root).as_posix())


def source_sha256(root: Path = DERIVE_DIR) -> str:
    """SHA-256 over the sources that shape a generated model folder (the manifest's
    ``source_sha256``).

    Covered: the derivation and code-generation modules, i.e. every ``*.py`` file of the
    sub-packages ``derive/planar/``, ``derive/chain/`` and ``derive/codegen/``, recursively
    (:func:`source_files`). Not covered: the files directly in ``derive/``, which are
    ``__init__.py`` (a docstring) and ``__main__.py`` (the command line: its options and their
    validation shape no generated file), and anything outside ``derive/`` (such as
    :mod:`armctl.base.tape`, which ``tests/test_freshness.py``'s regeneration covers).

    Each file adds its path relative to ``root`` (``planar/arm.py``), a NUL byte, its bytes and
    a NUL byte, in the order of :func:`source_files`; ``root`` is the ``derive/`` folder.
    """
    digest = hashlib.sha256()
    for path in source_files(root):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes()
                      + b"\0")
    return digest.hexdigest()


def check_output_folder(out_dir: Path) -> None:
    """Refuse an ``out_dir`` that is a file, the current folder (or holds it), inside a model
    folder, one that cannot be created or written, or a folder holding anything its generated
    model's manifest does not vouch for (checked before any derivation)."""
    out_dir = Path(out_dir)
    problem = name_problem(out_dir)
    if problem:
        raise OutputFolderError(f"--out {out_dir}: cannot create it: {problem}")
    problem = placement_problem(out_dir)
    if problem:
        raise OutputFolderError(f"--out {problem}")
    if not writable_parent(out_dir):
        raise OutputFolderError(f"--out {out_dir}: cannot create it: no writable folder holds it")
    if not out_dir.exists():
        return
    if not out_dir.is_dir():
        raise OutputFolderError(f"--out {out_dir}: exists and is not a folder")
    foreign = _not_ours(out_dir)
    if foreign:
        raise OutputFolderError(f"--out {out_dir}: holds {foreign}; choose an empty or new "
                                "folder (derive replaces only a model it wrote)")


_MODEL_KEYS = ("model", "files", "functions", "source_sha256", "tapes")


def _not_ours(folder: Path) -> str | None:
    """What in ``folder`` its manifest does not prove derive wrote, as a phrase, or None:
    the manifest must be a generated model's (:data:`_MODEL_KEYS`, ``files`` mapping names to
    SHA-256), and every other entry a listed file with that SHA-256."""
    from armctl.base.bounded import BoundedReadError, read_json

    present = sorted(folder.iterdir())
    if not present:
        return None
    manifest = folder / MANIFEST_NAME
    no_manifest = (f"{present[0]} and no {MANIFEST_NAME} of a generated model (with the SHA-256 "
                   "of every file)")
    try:
        record = read_json(manifest) if manifest.is_file() else None
    except (OSError, BoundedReadError):
        record = None
    if not (isinstance(record, dict) and all(key in record for key in _MODEL_KEYS)
            and isinstance(record["files"], dict)):
        return no_manifest
    files = record["files"]
    for entry in present:
        if entry.name == MANIFEST_NAME:
            continue
        if entry.name not in files or entry.is_symlink() or not entry.is_file():
            return f"{entry}, which is not part of its generated model"
        if not isinstance(files[entry.name], str) or _sha256(entry) != files[entry.name]:
            return f"{entry}, which has changed since derive wrote it"
    return None


def _signature(fun: ca.Function) -> dict:
    def ports(count, name, sparsity):
        return [{"name": name(i), "shape": list(sparsity(i).shape)} for i in range(count)]
    return {
        "inputs": ports(fun.n_in(), fun.name_in, fun.sparsity_in),
        "outputs": ports(fun.n_out(), fun.name_out, fun.sparsity_out),
        "instructions": int(fun.n_instructions()),
    }


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def c_identifier(name: str) -> str:
    """``name`` as CasADi's code generator accepts it for the C file: letters, digits and
    single underscores, starting with a letter (``my-arm`` -> ``my_arm``, ``2arm`` ->
    ``m_2arm``); a name that already is one is kept."""
    ident = re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9_]", "_", name)).strip("_") or "model"
    return ident if ident[0].isalpha() else f"m_{ident}"


def write_folder(out_dir: Path, functions: dict, fields: dict, name: str | None = None,
                 extra_files: dict | None = None) -> dict:
    """Write ``functions`` into ``out_dir`` with a manifest holding ``fields`` plus the
    source hash, tool versions, signatures and per-file SHA-256; returns the manifest.
    The model is called ``name`` (default the folder's name); its C file is named after
    :func:`c_identifier` of it. ``extra_files`` (file name -> bytes) are written beside
    them and listed (a URDF model's ``source.urdf``)."""
    out_dir = Path(out_dir)
    check_output_folder(out_dir)
    name = out_dir.name if name is None else name
    source = f"{c_identifier(name)}.c"
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    remove_leftovers(out_dir)
    tmp, lock = make_temporary(out_dir)
    try:
        files = {}
        for key, fun in functions.items():
            fun.save(str(tmp / f"{key}.casadi"))
            files[f"{key}.casadi"] = _sha256(tmp / f"{key}.casadi")
        tapes = {}
        for key, fun in functions.items():
            tape = tape_of(fun)
            tapes.update({f"{key}.{part}": tape[part] for part in TAPE_KEYS})
        with open(tmp / TAPES_NAME, "wb") as handle:
            write_npz(handle, tapes)
        files[TAPES_NAME] = _sha256(tmp / TAPES_NAME)
        gen = ca.CodeGenerator(source, {"with_header": False})
        for fun in functions.values():
            gen.add(fun)
        gen.generate(str(tmp) + "/")
        files[source] = _sha256(tmp / source)
        for file_name, data in (extra_files or {}).items():
            (tmp / file_name).write_bytes(data)
            files[file_name] = _sha256(tmp / file_name)
        manifest = {
            "model": name,
            **fields,
            "source_sha256": source_sha256(),
            "tools": {"python": ".".join(platform.python_version_tuple()[:2]),
                      "sympy": sp.__version__, "casadi": ca.__version__},
            "functions": {key: {"file": f"{key}.casadi", **_signature(fun)}
                          for key, fun in functions.items()},
            "c_source": source,
            "tapes": TAPES_NAME,
            "files": files,
        }
        (tmp / MANIFEST_NAME).write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        raise_if_interrupted()  # never swap in after a signal, even one a library swallowed
        _swap_in(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        release(lock)
    return manifest


def _swap_in(tmp: Path, out_dir: Path) -> None:
    """Replace ``out_dir`` by ``tmp`` with renames only (the old folder is kept until the
    new one is in place). The old folder is checked again once renamed aside (locked, so no
    cleaner takes it, and where nothing can be added by its name): if it gained or changed
    a file since the first check, it is put back as it was and the swap is refused."""
    with signals_held():
        check_output_folder(out_dir)
        if not out_dir.exists():
            tmp.rename(out_dir)
            return
        old_lock = lock_folder(out_dir, wait=True)
        try:
            old = leftover_name(out_dir, "old")
            out_dir.rename(old)
            foreign = _not_ours(old)
            if foreign:
                old.rename(out_dir)
                raise OutputFolderError(f"--out {out_dir}: changed while deriving (it holds "
                                        f"{foreign.replace(str(old), str(out_dir))}), so it is "
                                        "left as it was; derive again into another folder")
            try:
                tmp.rename(out_dir)
            except BaseException:
                old.rename(out_dir)
                raise
            shutil.rmtree(old)  # only the generated files its manifest vouched for
        finally:
            release(old_lock)

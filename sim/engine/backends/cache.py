"""Compile generated C to shared libraries once, cache them on disk, load them back.

The caller writes the C source (CasADi's code for its functions plus a driver) and
names what determines it: the cache key is the SHA-256 of those key parts (callers
pass the functions' CasADi serialisations, which hold the whole graph: the generated
model, the law and its gains, the step), the engine's own sources (they write the C),
the CasADi version, the compiler (its path and ``--version``), its flags and libraries,
and, for code built with ``-march=native``, the CPU's instruction-set flags, so any
change to any of them compiles anew and a cache shared between machines never loads code
another CPU cannot run. Each entry is
``<name>-<key>.so`` beside ``<name>-<key>.json`` holding the library's own SHA-256;
an entry whose library does not match, or does not load, is rebuilt. Libraries are
loaded with ``ctypes`` (each in its own namespace). Without a compiler
:func:`load_or_build` raises; the simulator then runs the CasADi virtual machine
instead, after a one-line warning.
"""
from __future__ import annotations

import atexit
import ctypes
import errno
import functools
import hashlib
import json
import os
import platform
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca

from armctl.base.interrupts import run_child
from sim.core.user_cache import cache_dir

__all__ = ["cache_dir", "find_compiler", "cache_key", "load_or_build", "engine_hash",
           "COMPILE_FLAGS", "NATIVE_COMPILE_FLAGS"]

# -Bsymbolic binds a library's calls to its own functions, so two cached libraries that
# export the same names (run_ismc for two gain sets, say) can never call into each other
COMPILE_FLAGS = ("-O3", "-ffp-contract=off", "-shared", "-fPIC", "-Wl,-Bsymbolic")
#: The same for this CPU's instruction set (the scalar loop's first choice): with
#: ``-ffp-contract=off`` no multiply-add is fused, so every operation rounds as in the
#: portable build and the results are the same bits; the code is only shorter (three-operand
#: forms), and the cache key holds the CPU.
NATIVE_COMPILE_FLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-shared", "-fPIC",
                        "-Wl,-Bsymbolic")


def find_compiler() -> str | None:
    """``$CC`` if set (empty means none), else ``gcc``, else ``cc``, else None."""
    if "CC" in os.environ:
        return shutil.which(os.environ["CC"]) if os.environ["CC"] else None
    return shutil.which("gcc") or shutil.which("cc")


_ENGINE_DIR = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=1)
def engine_hash() -> str:
    """SHA-256 over the engine package's sources (``sim/engine/**.py``): they write the C."""
    digest = hashlib.sha256()
    for path in sorted(_ENGINE_DIR.rglob("*.py")):
        digest.update(str(path.relative_to(_ENGINE_DIR)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


@functools.lru_cache(maxsize=None)
def compiler_identity(compiler: str) -> str:
    """The first line of ``compiler --version`` (empty if it does not answer)."""
    try:
        done = subprocess.run([compiler, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return ""
    return (done.stdout.splitlines() or [""])[0]


@functools.lru_cache(maxsize=1)
def cpu_identity() -> str:
    """The instruction-set flags of this CPU (``/proc/cpuinfo``), else the machine name."""
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith(("flags", "Features")):
                    return " ".join(sorted(line.split(":", 1)[1].split()))
    except OSError:
        pass
    return platform.machine()


def cache_key(parts, compiler: str, flags=COMPILE_FLAGS, libs=("-lm",)) -> str:
    """SHA-256 over the caller's key parts, the engine's sources, the CasADi version, the
    compiler (path and version), its flags and libraries, and the CPU for native code."""
    native = any(f.startswith("-march=native") for f in flags)
    digest = hashlib.sha256()
    for part in (*parts, engine_hash(), ca.__version__, compiler, compiler_identity(compiler),
                 " ".join(flags), " ".join(libs), cpu_identity() if native else ""):
        digest.update(str(part).encode() + b"\0")
    return digest.hexdigest()


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _load_entry(lib: Path, meta: Path, symbol: str):
    """``(library, None)``, or ``(None, why)`` if its record is missing or wrong or it does
    not load (``why`` is the loader's own message)."""
    try:
        recorded = json.loads(meta.read_text())["sha256"]
        if recorded != _sha256(lib):
            return None, f"{lib.name} does not match its record"
        handle = ctypes.CDLL(str(lib))
        getattr(handle, symbol)
        return handle, None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        return None, str(err)


_FALLBACK: dict[str, Path] = {}


def _usable(cache: Path) -> str | None:
    """None if libraries can be written into ``cache``, else why not."""
    try:
        cache.mkdir(parents=True, exist_ok=True)
        os.rmdir(tempfile.mkdtemp(prefix=".probe-", dir=cache))
    except OSError as err:
        return err.strerror or str(err)
    return None


def _fallback(cache: Path, why: str) -> Path:
    """A temporary cache for this process, announced once per unusable cache location."""
    key = str(cache)
    if key not in _FALLBACK:
        _FALLBACK[key] = Path(tempfile.mkdtemp(prefix="armctl-cache-"))
        atexit.register(shutil.rmtree, _FALLBACK[key], True)
        warnings.warn(f"the engine cache {cache} cannot be written ({why}); compiling into "
                      f"{_FALLBACK[key]} for this run (set ARMCTL_CACHE to a writable folder)",
                      RuntimeWarning, stacklevel=3)
    return _FALLBACK[key]


def _build(name: str, write_source, compiler: str, flags, libs, lib: Path, meta: Path,
           key: str) -> None:
    lib.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        source = Path(tmp) / f"{name}.c"
        write_source(source)
        built = Path(tmp) / lib.name
        # its own process group, which SIGTERM ends whole (cc1 and as too), with its own
        # temporaries (cc*.s) in tmp, removed with it (armctl.base.interrupts)
        done = run_child([compiler, *flags, str(source), "-o", str(built), *libs],
                         env={**os.environ, "TMPDIR": tmp})
        if done.returncode != 0:
            if "No space left on device" in done.stderr:  # the cache's disk, not the code
                raise OSError(errno.ENOSPC, "No space left on device", str(built))
            raise RuntimeError(f"{compiler} failed on the generated {name}.c:\n{done.stderr[-2000:]}")
        info = {"function": name, "key": key, "casadi": ca.__version__,
                "compiler": compiler, "flags": list(flags), "sha256": _sha256(built)}
        os.replace(built, lib)  # library first, then the record that vouches for it
        meta_tmp = Path(tmp) / meta.name
        meta_tmp.write_text(json.dumps(info, indent=2) + "\n")
        os.replace(meta_tmp, meta)


def load_or_build(name: str, key_parts, write_source, cache: Path | None = None, *,
                  symbol: str, flags=COMPILE_FLAGS, libs=("-lm",)):
    """Return ``(library, origin)``: the shared library ``name`` from the cache (a
    ``ctypes.CDLL`` that exports ``symbol``), compiled first if missing, stale or corrupt.

    ``write_source(path)`` writes the C source; ``key_parts`` must determine that source
    completely, so that a cache hit needs no code generation. ``origin`` is ``"compiled"``
    (built now) or ``"cached"`` (loaded from disk). Raises RuntimeError without a C
    compiler (see :func:`find_compiler`).
    """
    compiler = find_compiler()
    if compiler is None:
        raise RuntimeError("no C compiler found (set CC or install gcc)")
    cache = Path(cache) if cache is not None else cache_dir()
    key = cache_key(key_parts, compiler, flags, libs)
    stem = f"{name}-{key[:24]}"

    def entry(folder: Path) -> tuple[Path, Path]:
        return folder / f"{stem}.so", folder / f"{stem}.json"

    lib, meta = entry(cache)
    if lib.is_file() and meta.is_file():
        loaded, _ = _load_entry(lib, meta, symbol)
        if loaded is not None:
            return loaded, "cached"
    why = _usable(cache)
    if why is not None:
        lib, meta = entry(_fallback(cache, why))
    try:
        try:
            _build(name, write_source, compiler, flags, libs, lib, meta, key)
        except OSError as err:  # the write failed, not the probe (a full disk, say)
            if why is not None:
                raise
            lib, meta = entry(_fallback(cache, err.strerror or str(err)))  # as if unusable
            _build(name, write_source, compiler, flags, libs, lib, meta, key)
    except OSError as err:  # the temporary cache too: the caller runs the VM instead
        raise RuntimeError(f"cannot write the compiled {name} into {lib.parent} "
                           f"({err.strerror or err})") from None
    loaded, why = _load_entry(lib, meta, symbol)
    if loaded is None:
        for path in (lib, meta):  # nothing unusable stays in the cache
            path.unlink(missing_ok=True)
        raise RuntimeError(f"compiled {lib.name} but could not load it: {why}")
    return loaded, "compiled"

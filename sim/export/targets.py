"""The exported controller on other targets: a Cortex-M7 build's size and stack, aarch64.

:func:`cortex_m7_build` compiles ``<prefix>.c`` with Debian's ``arm-none-eabi-gcc`` for a
Cortex-M7 with its double-precision FPU (:data:`CORTEX_M7_FLAGS`, the strict warnings and
``-fstack-usage``) and reports the object's code size (``.text``, bytes), its data
(``.data + .bss``: zero for an export, which holds no writable globals), the stack of
``<prefix>_step`` and ``<prefix>_init`` (bytes, from GCC's ``.su`` file: ``static`` means
fixed, with no recursion or variable-length arrays) and the state struct's RAM, checked by
the compiler against :func:`sim.export.write.state_bytes`. :func:`aarch64_run` builds the
harness with its Makefile for aarch64 (``aarch64-linux-gnu-gcc``, linked statically) and
runs it under ``qemu-aarch64``.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from armctl.base.interrupts import run_child

__all__ = ["CORTEX_M7", "CORTEX_M7_FLAGS", "AARCH64_CC", "QEMU_AARCH64", "TargetBuild",
           "cortex_m7_build", "aarch64_run", "missing_tools"]

CORTEX_M7 = "arm-none-eabi-gcc"
#: The issue's flags for a Cortex-M7 with the FPv5 double-precision FPU, hard-float ABI.
CORTEX_M7_FLAGS = ("-mcpu=cortex-m7", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv5-d16",
                   "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic")
AARCH64_CC = "aarch64-linux-gnu-gcc"
QEMU_AARCH64 = "qemu-aarch64"


def missing_tools(*tools: str) -> list[str]:
    """The tools of ``tools`` that are not on the PATH; for :data:`CORTEX_M7`, also its C
    library (``libnewlib-arm-none-eabi``: ``<math.h>``) if the compiler cannot find it."""
    missing = [t for t in tools if shutil.which(t) is None]
    if CORTEX_M7 in tools and CORTEX_M7 not in missing:
        done = subprocess.run([CORTEX_M7, "-E", "-x", "c", "-", "-o", os.devnull],
                              input="#include <math.h>\n", capture_output=True, text=True,
                              timeout=60)
        if done.returncode != 0:
            missing.append("libnewlib-arm-none-eabi")
    return missing


@dataclass(frozen=True)
class TargetBuild:
    """A Cortex-M7 object of an export (see the module docstring); sizes in bytes."""

    text: int
    data: int
    stack: dict
    state: int

    def summary(self, prefix: str) -> str:
        stack = ", ".join(f"{name} {size}" for name, size in self.stack.items())
        return (f"Cortex-M7: code {self.text} B, data {self.data} B, stack {stack} B, "
                f"sizeof({prefix}_state) {self.state} B")


def _run(args, cwd: Path) -> str:
    done = run_child(list(args), cwd=cwd)
    if done.returncode != 0:
        raise RuntimeError(f"{args[0]} failed: {(done.stderr or done.stdout).strip()[:500]}")
    return done.stdout


def cortex_m7_build(folder: Path, prefix: str, state_bytes: int) -> TargetBuild:
    """Compile ``folder/<prefix>.c`` for a Cortex-M7 (object ``<prefix>.m7.o``) and report its
    :class:`TargetBuild`; raise RuntimeError if it does not compile or if the state struct's
    size is not ``state_bytes``."""
    folder = Path(folder)
    obj = f"{prefix}.m7.o"
    _run([CORTEX_M7, *CORTEX_M7_FLAGS, "-fstack-usage", "-c", f"{prefix}.c", "-o", obj], folder)
    probe = folder / f"{prefix}_m7_size.c"
    probe.write_text(f'#include "{prefix}.h"\n/* fails to compile unless sizeof is as reported */\n'
                     f"typedef char {prefix}_state_size[sizeof({prefix}_state) == "
                     f"{state_bytes} ? 1 : -1];\n")
    try:
        _run([CORTEX_M7, *CORTEX_M7_FLAGS, "-Wno-unused-local-typedefs", "-c", probe.name,
              "-o", f"{prefix}_m7_size.o"], folder)
    finally:
        probe.unlink(missing_ok=True)
        (folder / f"{prefix}_m7_size.o").unlink(missing_ok=True)
    sizes = _run(["arm-none-eabi-size", "-A", obj], folder)
    sections = {}
    for line in sizes.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit():
            sections[parts[0]] = int(parts[1])
    text = sum(v for k, v in sections.items() if k.startswith(".text") or k.startswith(".rodata"))
    data = sum(v for k, v in sections.items() if k.startswith((".data", ".bss")))
    stack = {}
    for line in (folder / f"{prefix}.m7.su").read_text().splitlines():
        where, size, kind = line.rsplit("\t", 2)
        name = where.rsplit(":", 1)[-1]
        if name in (f"{prefix}_step", f"{prefix}_init") or "static" not in kind:
            stack[name] = int(size) if "static" in kind else -1
    return TargetBuild(text=text, data=data, stack=stack, state=state_bytes)


def aarch64_run(folder: Path, prefix: str) -> Path:
    """Build the harness of the export in ``folder`` for aarch64 in ``folder/aarch64`` (the
    same Makefile and flags, ``CC=aarch64-linux-gnu-gcc LDFLAGS=-static``), run it under
    ``qemu-aarch64`` and return its CSV; raise RuntimeError if a step fails."""
    folder = Path(folder)
    build = folder / "aarch64"
    build.mkdir(exist_ok=True)
    for name in (f"{prefix}.h", f"{prefix}.c", "harness.c", "Makefile"):
        shutil.copyfile(folder / name, build / name)
    _run(["make", "-s", f"CC={AARCH64_CC}", "LDFLAGS=-static", "harness"], build)
    _run([QEMU_AARCH64, "./harness", "harness.csv"], build)
    return build / "harness.csv"

"""W runs in lockstep, one per SIMD lane of the CPU: the batch backend.

The closed-loop step is generated for W lanes (:mod:`sim.engine.backends.codegen`) and
compiled with ``-march=native`` (``-ffp-contract=off``, so no fused multiply-add changes a
rounding). W is 8 with AVX-512, 4 with AVX2, 2 otherwise. Every input is per lane: lane
``l`` can have its own initial state, plant, references, disturbance, gains, hardware
inputs and exogenous rows. A :class:`LaneState` is advanced chunk by chunk, so that several
lane groups can share one chunk of exogenous input (the robustness study draws each
sample's noise once for all its runs) and memory stays bounded for any horizon.

``math="exact"`` calls libm per lane for the transcendental functions, so every lane equals
the scalar engine bit for bit; ``math="fast"`` uses glibc's libmvec (documented to 4 ulp),
so lanes agree with the scalar engine to rounding in one step (chattering laws amplify
that difference over a run, as they do any perturbation of the order of rounding).
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Literal

import numpy as np

from sim.engine.backends.cache import load_or_build
from sim.engine.backends.codegen import LIBMVEC
from sim.engine.backends.driver import LANES_SUFFIX, write_lanes_source
from sim.engine.layout import RunLayout

__all__ = ["LaneMath", "LanesBackend", "LaneState", "native_width", "LANE_FLAGS"]

LaneMath = Literal["exact", "fast"]
LANE_FLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-shared", "-fPIC",
              "-Wl,-Bsymbolic")
_POINTER = ctypes.c_void_p


@lru_cache(maxsize=1)
def native_width() -> int:
    """Lanes of doubles per vector register on this CPU: 8 (AVX-512F), 4 (AVX2) or 2."""
    try:
        flags = next((line.split(":", 1)[1].split() for line in
                      Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("flags")),
                     [])
    except OSError:
        flags = []
    if "avx512f" in flags:
        return 8
    if "avx2" in flags:
        return 4
    return 2


@dataclass
class LaneState:
    """W runs in flight: their carried states and constant inputs, lane-interleaved."""

    z: np.ndarray          # (nz * W,)
    constants: dict        # name -> (rows * W,)
    table: object          # C array of pointers to the constants
    runs: int              # how many lanes hold real runs (the rest repeat the last one)
    taken: int = 0         # steps advanced so far


def interleave(rows: list[np.ndarray], width: int) -> np.ndarray:
    """``rows[l]`` (one vector per run) as one lane-interleaved vector, padded to ``width``
    lanes by repeating the last run."""
    padded = list(rows) + [rows[-1]] * (width - len(rows))
    return np.ascontiguousarray(np.stack(padded, axis=1).ravel())


class LanesBackend:
    """The compiled lane driver of :mod:`sim.engine.backends.driver` for one closed loop."""

    kind = "lanes"

    def __init__(self, name: str, step, layout: RunLayout, key_parts, cache=None, *,
                 width: int | None = None, math: LaneMath = "fast"):
        if math not in ("exact", "fast"):
            raise ValueError(f"math {math!r}; choose from ['exact', 'fast']")
        self.layout, self.math = layout, math
        self.width = native_width() if width is None else int(width)
        fast = math == "fast" and self.width in LIBMVEC
        libs = ("-lmvec", "-lm") if fast else ("-lm",)

        def write_source(path):
            write_lanes_source(path, name, step, layout, self.width, "fast" if fast else "exact")

        key = [*key_parts, "lanes", self.width, math]
        library, origin = load_or_build(f"{name}_lanes{self.width}", key, write_source, cache,
                                        symbol=name + LANES_SUFFIX, flags=LANE_FLAGS, libs=libs)
        self.cache_hit = origin == "cached"
        self._drive = getattr(library, name + LANES_SUFFIX)
        self._drive.restype = ctypes.c_longlong
        self._drive.argtypes = [_POINTER, _POINTER, _POINTER, _POINTER, ctypes.c_longlong]
        self._library = library

    def start(self, z0s: list[np.ndarray], constants: list[dict]) -> LaneState:
        """Lanes for up to W runs from their initial carried states and constant inputs."""
        if not 1 <= len(z0s) <= self.width:
            raise ValueError(f"a lane group holds 1..{self.width} runs, got {len(z0s)}")
        z = interleave(z0s, self.width)
        packed = {name: interleave([c[name] for c in constants], self.width)
                  for name in self.layout.constants}
        arrays = [packed[name] for name in self.layout.constants]
        table = (_POINTER * len(arrays))(*[a.ctypes.data_as(_POINTER) for a in arrays])
        return LaneState(z=z, constants=packed, table=table, runs=len(z0s))

    def advance(self, state: LaneState, steps: int, w: list[np.ndarray | None] | None = None) -> int:
        """Advance every lane by up to ``steps`` steps (each lane's ``w`` rows, if any);
        returns the steps taken (fewer only when every lane has diverged)."""
        pointers = None
        if w is not None:
            rows = list(w) + [w[-1]] * (self.width - len(w))
            keep = [None if r is None else np.ascontiguousarray(r, dtype=float) for r in rows]
            pointers = (_POINTER * self.width)(*[None if r is None else r.ctypes.data_as(_POINTER)
                                                 for r in keep])
        z_end = np.empty_like(state.z)
        taken = self._drive(state.z.ctypes.data_as(_POINTER), z_end.ctypes.data_as(_POINTER),
                            ctypes.cast(state.table, _POINTER),
                            None if pointers is None else ctypes.cast(pointers, _POINTER), steps)
        state.z, state.taken = z_end, state.taken + int(taken)
        return int(taken)

    def lane(self, state: LaneState, l: int) -> np.ndarray:
        """The carried state of lane ``l``."""
        return state.z[l::self.width]

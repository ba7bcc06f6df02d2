"""The compiled backend: the C driver of :mod:`sim.engine.backends.driver`, through ctypes."""
from __future__ import annotations

import ctypes

import numpy as np

from sim.engine.backends.driver import DRIVE_SUFFIX
from sim.engine.layout import RunLayout

__all__ = ["CompiledBackend"]

_POINTER = ctypes.c_void_p


def _ptr(a: np.ndarray | None):
    return None if a is None else a.ctypes.data_as(_POINTER)


def constants_table(layout: RunLayout, constants: dict):
    """A C array of pointers to the constant inputs, in :attr:`RunLayout.constants` order."""
    arrays = [constants[name] for name in layout.constants]
    return (_POINTER * len(arrays))(*[a.ctypes.data_as(_POINTER) for a in arrays])


class CompiledBackend:
    """One run at a time in the compiled driver ``<name>_drive`` of a loaded library."""

    kind = "compiled"

    def __init__(self, library, name: str, layout: RunLayout):
        self.layout = layout
        self._drive = getattr(library, name + DRIVE_SUFFIX)
        self._drive.restype = ctypes.c_longlong
        self._drive.argtypes = [_POINTER, _POINTER, _POINTER, _POINTER, ctypes.c_longlong,
                                ctypes.c_longlong, _POINTER, _POINTER, _POINTER]
        self._library = library  # keeps the library loaded as long as the backend lives

    def run(self, z0: np.ndarray, constants: dict, w, steps: int, save_every: int,
            rec_z=None, rec_u=None, rec_u_cmd=None) -> tuple[np.ndarray, int]:
        z_end = np.empty_like(z0)
        table = constants_table(self.layout, constants)
        taken = self._drive(_ptr(z0), _ptr(z_end), ctypes.cast(table, _POINTER), _ptr(w),
                            steps, save_every, _ptr(rec_z), _ptr(rec_u), _ptr(rec_u_cmd))
        return z_end, int(taken)

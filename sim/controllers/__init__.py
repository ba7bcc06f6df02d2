"""Controllers: one module per law, each exporting ``SPEC``; found by scanning this package.

A new controller is one new file ``sim/controllers/<name>.py`` defining
``SPEC = ControllerSpec(...)``; nothing else in the tree needs to change.
"""
from __future__ import annotations

import importlib
import pkgutil

from sim.controllers.base import ControllerSpec

__all__ = ["registry", "ControllerSpec"]


def registry() -> dict[str, ControllerSpec]:
    """All controller specs by name, in the paper's order first, then alphabetical."""
    specs = {}
    for info in pkgutil.iter_modules(__path__):
        if info.name == "base":
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        spec = getattr(module, "SPEC", None)
        if isinstance(spec, ControllerSpec):
            specs[spec.name] = spec
    order = {"ismc": 0, "oismc": 1, "lqrt": 2}
    return dict(sorted(specs.items(), key=lambda kv: (order.get(kv[0], 9), kv[0])))

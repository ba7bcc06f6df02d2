"""Controllers: one module per law, each exporting ``SPEC``; found by scanning this package.

A new controller is one new file ``sim/controllers/<name>.py`` defining
``SPEC = ControllerSpec(...)``; nothing else in the tree needs to change. The
registry is the only list of controllers: names, titles, colours and order come
from the specs.
"""
from __future__ import annotations

import importlib
import pkgutil

from sim.controllers.base import ControllerSpec

__all__ = ["registry", "ControllerSpec"]


def registry() -> dict[str, ControllerSpec]:
    """All controller specs by name, ordered by ``(spec.order, name)``."""
    specs = {}
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        spec = getattr(module, "SPEC", None)
        if isinstance(spec, ControllerSpec):
            specs[spec.name] = spec
    return dict(sorted(specs.items(), key=lambda kv: (kv[1].order, kv[0])))

"""Controllers: one module per law, each exporting ``SPEC``; found by scanning this package.

A new controller is one new file ``sim/controllers/<name>.py`` defining
``SPEC = ControllerSpec(name="<name>", ...)``; nothing else in the tree needs to change. The
registry is the only list of controllers: names, titles, colours and order come from the
specs. :func:`names` (every law) and :func:`paper_names` (the paper's: ``SPEC.paper``) read
them without importing the modules (command-line help stays fast); :func:`registry` imports
them; :func:`title` and :func:`color` are what tables, figures and animations show of a
controller.
"""
from __future__ import annotations

import ast
import importlib
import pkgutil
from pathlib import Path

from sim.controllers.spec import ControllerSpec

__all__ = ["registry", "names", "paper_names", "default_names", "title", "color",
           "ControllerSpec"]

_DEFAULT_ORDER = 100


def _declared(path: Path) -> tuple[str, int, bool] | None:
    """``(name, order, paper)`` of a module's ``SPEC = ControllerSpec(...)``, read from its
    source; None for a module without one, or whose name, order or paper flag are not plain
    literals."""
    try:
        tree = ast.parse(path.read_text())
    except (OSError, SyntaxError, ValueError):
        return None
    for node in tree.body:
        if not (isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "SPEC"
                                                     for t in node.targets)):
            continue
        call = node.value
        if not isinstance(call, ast.Call):
            return None
        fields = {kw.arg: kw.value for kw in call.keywords}
        if "name" not in fields and call.args:
            fields["name"] = call.args[0]
        try:
            name = ast.literal_eval(fields["name"])
            order = ast.literal_eval(fields["order"]) if "order" in fields else _DEFAULT_ORDER
            paper = ast.literal_eval(fields["paper"]) if "paper" in fields else False
        except (KeyError, ValueError):
            return None
        plain = isinstance(name, str) and isinstance(order, int) and isinstance(paper, bool)
        return (name, order, paper) if plain else None
    return None


def _declarations() -> dict[str, tuple[int, bool]]:
    """``{name: (order, paper)}`` of every registered controller, from the modules' source
    text (a module whose SPEC is not written with literals is imported to read it)."""
    found = {}
    for info in pkgutil.iter_modules(__path__):
        path = Path(info.module_finder.path) / f"{info.name}.py"
        declared = _declared(path)
        if declared is None and "SPEC" in _text(path):
            spec = getattr(importlib.import_module(f"{__name__}.{info.name}"), "SPEC", None)
            declared = ((spec.name, spec.order, spec.paper) if isinstance(spec, ControllerSpec)
                        else None)
        if declared is not None:
            found[declared[0]] = declared[1:]
    return found


def _in_order(found: dict[str, tuple[int, bool]]) -> list[str]:
    return sorted(found, key=lambda name: (found[name][0], name))


def names() -> list[str]:
    """The registered controllers' names in registry order (``(order, name)``), read without
    importing the modules."""
    return _in_order(_declarations())


def paper_names() -> list[str]:
    """The names of the paper's controllers (those whose ``SPEC.paper`` is true: ISMC, OISMC,
    LQRT) in registry order, read like :func:`names`."""
    found = _declarations()
    return [name for name in _in_order(found) if found[name][1]]


def _text(path: Path) -> str:
    try:
        return path.read_text()
    except OSError:
        return ""


def registry() -> dict[str, ControllerSpec]:
    """All controller specs by name, ordered by ``(spec.order, name)``."""
    specs = {}
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        spec = getattr(module, "SPEC", None)
        if isinstance(spec, ControllerSpec):
            specs[spec.name] = spec
    return dict(sorted(specs.items(), key=lambda kv: (kv[1].order, kv[0])))


#: matplotlib's default colour cycle ("tab10"), for controllers that declare no colour
_CYCLE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
          "#7f7f7f", "#bcbd22", "#17becf")


def title(controller: str) -> str:
    """The registered title of ``controller`` ("ISMC"), or its name if it is not registered."""
    spec = registry().get(controller)
    return spec.title if spec else controller


def color(controller: str) -> str:
    """The controller's registered colour, else one of matplotlib's default cycle, fixed by
    its place in the registry (or by its name, if it is not registered)."""
    specs = registry()
    spec = specs.get(controller)
    if spec is not None and spec.color:
        return spec.color
    slot = list(specs).index(controller) if spec is not None else sum(map(ord, controller))
    return _CYCLE[slot % len(_CYCLE)]


def default_names(model) -> list[str]:
    """The laws a study runs on ``model`` when none are named: the paper's
    (:func:`paper_names`) on the paper's arm (:attr:`sim.core.model.Model.is_paper_arm`), so
    that its study is the paper's, and every registered law on any other arm."""
    return paper_names() if model.is_paper_arm else names()

"""The layers import one way, without cycles; every study has the same shape.

    armctl.base          <- derive            (derive never imports sim)
    armctl.base          <- sim               (sim never imports derive)

inside ``sim``, each layer imports only those listed for it in :data:`ALLOWED`:

    core <- controllers <- engine <- studies.common <- studies.paper <- studies.<other>
    core, controllers    <- animation <- studies   (drawing a saved run needs no study)
    core, engine         <- identification <- cli  (the engine's compiler cache for Y)
    core, controllers, engine, studies.common <- export <- cli  (a designed law as C)
    everything           <- cli <- the ``python -m sim.<name>`` entry shims

Every sub-package of ``sim/studies`` other than ``common`` is a study with the parts of
:data:`STUDY_PARTS`; ``docs/contributing.md`` says how to add one.
"""
import ast
from pathlib import Path

import pytest

from armctl.commands import COMMANDS

ROOT = Path(__file__).resolve().parent.parent
SIM = ROOT / "sim"

ALLOWED = {
    "core": set(),
    "controllers": {"core"},
    "engine": {"core", "controllers"},
    "studies.common": {"core", "controllers", "engine"},
    "studies.paper": {"core", "controllers", "engine", "animation", "studies.common"},
    "studies": {"core", "controllers", "engine", "animation", "studies.common", "studies.paper"},
    "animation": {"core", "controllers"},
    "identification": {"core", "engine"},
    "export": {"core", "controllers", "engine", "studies.common"},
    "cli": {"core", "controllers", "engine", "studies.common", "studies.paper", "studies",
            "animation", "identification", "export"},
    "entry": {"cli"},
}
#: module -> what every study sub-package holds: a spec (its settings, validated), ``run``,
#: the result (a dataclass that writes its own JSON) and its report.
STUDY_PARTS = {"spec": "a frozen dataclass of the study's settings",
               "run": "def run(spec, ...) -> result",
               "result": "a dataclass with a write(folder) method",
               "report": "text (and figures) of a result"}
MAX_MODULES = 12


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 2 and parts[1] in COMMANDS_SHIMS:
        return "entry"
    if len(parts) >= 3 and parts[1] == "studies":
        if parts[2] in ("common", "paper"):
            return f"studies.{parts[2]}"
        return "studies"
    if len(parts) >= 2 and parts[1] in ALLOWED:
        return parts[1]
    if module == "sim":
        return "core"
    raise AssertionError(f"{module}: a module outside every layer of sim/ (put it in core/ or "
                         "a sub-package)")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


COMMANDS_SHIMS = {c.shim.split(".")[1] for c in COMMANDS.values() if c.shim}
GRAPH = {_module_name(p): _imports(p) for p in sorted(SIM.rglob("*.py"))}
BASE = {_module_name(p): _imports(p) for p in sorted((ROOT / "armctl" / "base").rglob("*.py"))}
DERIVE = {_module_name(p): _imports(p) for p in sorted((ROOT / "derive").rglob("*.py"))}
STUDIES = sorted(p.parent for p in (SIM / "studies").glob("*/__init__.py")
                 if p.parent.name != "common")


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_sim_never_imports_sympy_or_derive(module):
    bad = {m for m in GRAPH[module] if m.split(".")[0] in ("sympy", "derive")}
    assert not bad, f"{module} imports {sorted(bad)}"


@pytest.mark.parametrize("module", sorted(DERIVE))
def test_derive_never_imports_sim(module):
    bad = {m for m in DERIVE[module] if m.split(".")[0] == "sim"}
    assert not bad, f"{module} imports {sorted(bad)}"


@pytest.mark.parametrize("module", sorted(BASE))
def test_the_base_imports_neither_pipeline(module):
    bad = {m for m in BASE[module] if m.split(".")[0] in ("sim", "derive", "sympy")
           or m.startswith("armctl.") and not m.startswith("armctl.base")}
    assert not bad, f"{module} imports {sorted(bad)}"


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_imports_point_down_the_layers(module):
    layer = _layer(module)
    for target in GRAPH[module]:
        if target.startswith("armctl."):
            assert target.startswith("armctl.base") or target == "armctl.commands", \
                f"{module} imports {target}: sim stands on armctl.base only"
            continue
        if not target.startswith("sim."):
            continue
        other = _layer(target)
        assert other == layer or other in ALLOWED[layer], \
            f"{module} ({layer}) imports {target} ({other})"


def test_studies_do_not_import_each_other():
    for module, targets in GRAPH.items():
        parts = module.split(".")
        if len(parts) < 3 or parts[1] != "studies" or parts[2] in ("common", "paper"):
            continue
        for target in targets:
            t = target.split(".")
            assert not (len(t) >= 3 and t[1] == "studies" and t[2] not in
                        ("common", "paper", parts[2])), f"{module} imports {target}"


def test_no_import_cycles():
    modules = set(GRAPH)
    edges = {m: {t for t in GRAPH[m] if t in modules and t != m} for m in modules}
    state: dict[str, int] = {}

    def visit(m, path):
        state[m] = 1
        for t in sorted(edges[m]):
            if state.get(t) == 1:
                raise AssertionError("import cycle: " + " -> ".join(path + [m, t]))
            if t not in state:
                visit(t, path + [m])
        state[m] = 2

    for m in sorted(modules):
        if m not in state:
            visit(m, [])


def test_no_folder_holds_more_than_twelve_modules():
    for root in (SIM, ROOT / "derive", ROOT / "armctl"):
        for folder in sorted({root} | {init.parent for init in root.rglob("__init__.py")}):
            modules = [p for p in folder.glob("*.py") if p.name != "__init__.py"
                       and _layer_of_shim(p) != "entry"]
            assert len(modules) <= MAX_MODULES, f"{folder} holds {len(modules)} modules"


def _layer_of_shim(path: Path) -> str:
    return "entry" if path.parent == SIM and path.stem in COMMANDS_SHIMS else "module"


def test_the_sim_top_level_holds_only_entry_shims():
    for path in SIM.glob("*.py"):
        if path.name == "__init__.py":
            continue
        assert path.stem in COMMANDS_SHIMS, \
            f"sim/{path.name} is neither a package nor a shim of armctl.commands.COMMANDS"
        tree = ast.parse(path.read_text())
        code = [n for n in tree.body if not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant))]
        assert len(code) <= 4, f"sim/{path.name} holds logic; a shim only runs its command"


@pytest.mark.parametrize("study", STUDIES, ids=lambda p: p.name)
def test_every_study_has_the_same_parts(study):
    for part, what in STUDY_PARTS.items():
        path = study / f"{part}.py"
        assert path.is_file(), f"sim/studies/{study.name} has no {part}.py ({what})"
        tree = ast.parse(path.read_text())
        classes = [n for n in tree.body if isinstance(n, ast.ClassDef)]
        if part == "run":
            assert any(isinstance(n, ast.FunctionDef) and n.name == "run" for n in tree.body), \
                f"sim/studies/{study.name}/run.py defines no run()"
        if part == "spec":
            assert any(_decorated_frozen(c) for c in classes), \
                f"sim/studies/{study.name}/spec.py defines no frozen dataclass"
        if part == "result":
            import dataclasses
            import importlib

            module = importlib.import_module(f"sim.studies.{study.name}.result")
            assert any(dataclasses.is_dataclass(c) and callable(getattr(c, "write", None))
                       and c.__module__ == module.__name__ for c in vars(module).values()
                       if isinstance(c, type)), \
                f"sim/studies/{study.name}/result.py defines no dataclass with write()"


def _is_dataclass(node: ast.ClassDef) -> bool:
    return any("dataclass" in ast.unparse(d) for d in node.decorator_list)


def _decorated_frozen(node: ast.ClassDef) -> bool:
    return any("dataclass" in ast.unparse(d) and "frozen=True" in ast.unparse(d)
               for d in node.decorator_list)


def test_every_command_is_reached_the_same_way():
    """One list of commands: ``armctl NAME`` dispatches to it, its module has
    ``main(argv, prog)``, and its legacy ``python -m sim.X`` shim (if any) runs that main."""
    import importlib

    for name, command in COMMANDS.items():
        module = importlib.import_module(command.module)
        assert callable(getattr(module, "main", None)), f"{command.module} has no main()"
        if command.shim:
            shim = ast.parse((ROOT / (command.shim.replace(".", "/") + ".py")).read_text())
            assert any(isinstance(n, ast.ImportFrom) and n.module == command.module
                       for n in ast.walk(shim)), f"{command.shim} does not run {command.module}"

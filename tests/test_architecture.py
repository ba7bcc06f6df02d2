"""The layers of ``sim/`` import one way, without cycles, and never SymPy or ``derive``.

extensions -> study -> engine -> model; the controllers sit beside the engine; the
animation sits on the study, beside the extensions; the command-line layer sits on top of
everything.
"""
import ast
from pathlib import Path

import pytest

SIM = Path(__file__).resolve().parent.parent / "sim"

# a module of layer L may import from layers listed for L (and the foundation)
ALLOWED = {
    "foundation": set(),
    "controllers": {"foundation"},
    "engine": {"foundation", "controllers"},
    "study": {"foundation", "controllers", "engine"},
    "extensions": {"foundation", "controllers", "engine", "study"},
    "animation": {"foundation", "controllers", "engine", "study"},
    "cli": {"foundation", "controllers", "engine", "study", "extensions", "animation"},
    "entry": {"cli"},
}
FOUNDATION_OK = {"sim.engine.layout"}  # the packed-vector descriptions are shared vocabulary
# ``python -m sim.<name>`` shims onto sim/cli/<name>.py: no logic, not counted as modules
ENTRY_SHIMS = ("sim.compare", "sim.robustness", "sim.tune", "sim.animate", "sim.report",
               "sim.readings", "sim.hardware")


def _module_name(path: Path) -> str:
    parts = path.relative_to(SIM.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) > 1 and parts[1] in ALLOWED:
        return parts[1]
    if module in ENTRY_SHIMS:
        return "entry"
    return "foundation"


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


GRAPH = {_module_name(p): _imports(p) for p in sorted(SIM.rglob("*.py"))}


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_no_sympy_and_no_derive(module):
    bad = {m for m in GRAPH[module] if m.split(".")[0] in ("sympy", "derive")}
    assert not bad, f"{module} imports {sorted(bad)}"


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_imports_point_down_the_layers(module):
    layer = _layer(module)
    for target in GRAPH[module]:
        if not target.startswith("sim.") or target in FOUNDATION_OK:
            continue
        other = _layer(target)
        assert other == layer or other in ALLOWED[layer], f"{module} ({layer}) imports {target} ({other})"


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


def test_no_folder_holds_more_than_about_ten_modules():
    for folder in sorted(init.parent for init in SIM.rglob("__init__.py")):
        modules = [p for p in folder.glob("*.py") if p.name != "__init__.py"
                   and _module_name(p) not in ENTRY_SHIMS]
        assert len(modules) <= 11, f"{folder.name}/ holds {len(modules)} modules"

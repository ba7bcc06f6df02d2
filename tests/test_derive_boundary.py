"""derive stands alone: it never imports ``sim``, and its command line shapes no manifest.

``derive`` imports only itself, third-party packages and :mod:`armctl.base` (output folders,
the command wrapper), which imports neither ``derive`` nor ``sim``. Inside ``derive`` the two
pipelines (``planar/``, ``chain/``) are symbolic only; ``codegen/`` alone imports CasADi.
The manifests' ``source_sha256`` covers ``planar/``, ``chain/`` and ``codegen/``, not
``__main__.py``.
"""
from __future__ import annotations

import ast
import shutil
from pathlib import Path

import pytest

from derive.codegen.artifacts import source_files, source_sha256

REPO = Path(__file__).resolve().parent.parent
DERIVE = REPO / "derive"
BASE = REPO / "armctl" / "base"


def _module_name(path: Path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every module ``path`` imports, anywhere in it (inside functions too), as absolute
    names: ``import a.b``, ``from a import b`` (``a`` and ``a.b``), relative imports resolved,
    and ``importlib.import_module("a")`` / ``__import__("a")`` with a literal name."""
    tree = ast.parse(path.read_text(), filename=str(path))
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = parts[:len(parts) - node.level + 1]
                assert base, f"{path}: relative import beyond the top-level package"
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            found.add(target)
            found |= {f"{target}.{alias.name}" for alias in node.names if alias.name != "*"}
        elif isinstance(node, ast.Call) and node.args:
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            first = node.args[0]
            if name in ("import_module", "__import__") and isinstance(first, ast.Constant) \
                    and isinstance(first.value, str):
                found.add(first.value)
    return found


def _tops(names: set[str]) -> set[str]:
    return {name.split(".")[0] for name in names}


DERIVE_MODULES = sorted(DERIVE.rglob("*.py"))
BASE_MODULES = sorted(BASE.rglob("*.py"))


def _id(path: Path) -> str:
    return str(path.relative_to(REPO))


def test_the_walks_find_the_packages():
    assert len(DERIVE_MODULES) > 20 and len(BASE_MODULES) > 3
    assert "sim" in _tops(_imports(REPO / "tests" / "test_freshness.py"))  # the walk sees imports


@pytest.mark.parametrize("path", DERIVE_MODULES, ids=_id)
def test_derive_never_imports_sim(path):
    bad = sorted(name for name in _imports(path) if name.split(".")[0] == "sim")
    assert not bad, f"{_id(path)} imports {bad}"


@pytest.mark.parametrize("path", DERIVE_MODULES, ids=_id)
def test_derive_imports_of_armctl_are_armctl_base(path):
    bad = sorted(name for name in _imports(path) if name.split(".")[0] == "armctl"
                 and not name.startswith("armctl.base"))
    assert not bad, f"{_id(path)} imports {bad}"


@pytest.mark.parametrize("path", BASE_MODULES, ids=_id)
def test_armctl_base_imports_neither_sim_nor_derive(path):
    bad = sorted(name for name in _imports(path) if name.split(".")[0] in ("sim", "derive"))
    assert not bad, f"{_id(path)} imports {bad}"


@pytest.mark.parametrize("package", ["planar", "chain"])
def test_the_pipelines_are_symbolic_only(package):
    """planar/ and chain/ import neither CasADi nor codegen/; planar/ imports no chain/."""
    banned = {"casadi", "derive.codegen"} | ({"derive.chain"} if package == "planar" else set())
    for path in sorted((DERIVE / package).rglob("*.py")):
        bad = sorted(name for name in _imports(path)
                     if any(name == b or name.startswith(b + ".") for b in banned))
        assert not bad, f"{_id(path)} imports {bad}"


def test_no_folder_of_derive_holds_more_than_12_modules():
    for folder in sorted(init.parent for init in DERIVE.rglob("__init__.py")):
        modules = [p for p in folder.glob("*.py") if p.name != "__init__.py"]
        assert len(modules) <= 12, f"{_id(folder)}/ holds {len(modules)} modules"


def test_everything_the_model_writers_import_from_derive_is_hashed():
    """The derive modules that ``write_model`` and ``write_urdf_model`` load (their modules,
    what those import, and the packages holding them) are all in ``source_sha256``, but for
    ``derive/__init__.py``, which is a docstring only."""
    files = {_module_name(p): p for p in DERIVE_MODULES}
    todo, reached = ["derive.codegen.planar", "derive.codegen.chain"], set()
    while todo:
        name = todo.pop()
        if name in reached or name not in files:
            continue
        reached.add(name)
        parts = name.split(".")
        todo += [".".join(parts[:k]) for k in range(1, len(parts))]  # its packages run first
        todo += sorted(_imports(files[name]))
    hashed = {_module_name(p) for p in source_files()}
    assert reached - hashed == {"derive"}
    tree = ast.parse((DERIVE / "__init__.py").read_text())
    assert len(tree.body) == 1 and isinstance(tree.body[0], ast.Expr) \
        and isinstance(tree.body[0].value, ast.Constant)


@pytest.fixture
def derive_copy(tmp_path) -> Path:
    copy = tmp_path / "derive"
    shutil.copytree(DERIVE, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return copy


def test_editing_the_command_line_keeps_the_source_hash(derive_copy):
    before = source_sha256(derive_copy)
    assert before == source_sha256()  # the hash is of the contents, not of where they are
    main = derive_copy / "__main__.py"
    text = main.read_text()
    assert "NAME_MAX = 128" in text
    main.write_text(text.replace("NAME_MAX = 128", "NAME_MAX = 64")
                    + "\n# an option's validation changed\n")
    (derive_copy / "__init__.py").write_text('"""Another docstring."""\n')
    assert source_sha256(derive_copy) == before
    assert all(p.parent != derive_copy for p in source_files(derive_copy))


@pytest.mark.parametrize("module", ["planar/lagrange.py", "chain/dynamics.py",
                                    "codegen/artifacts.py", "codegen/planar.py"])
def test_editing_a_derivation_or_codegen_module_changes_the_source_hash(derive_copy, module):
    before = source_sha256(derive_copy)
    path = derive_copy / module
    path.write_text(path.read_text() + "\n# changed\n")
    assert source_sha256(derive_copy) != before


def test_a_new_module_of_a_sub_package_is_hashed(derive_copy):
    before = source_sha256(derive_copy)
    (derive_copy / "chain" / "extra.py").write_text('"""A new derivation module."""\n')
    assert source_sha256(derive_copy) != before

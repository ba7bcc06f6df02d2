"""README.md and docs/*.md: every code block is marked and checked, every python block marked
``run`` runs as shown, every command named exists with the options shown, links resolve.

How a block is marked, and what runs it: :mod:`tests.doc_blocks` (``make docs-check``
runs the shell blocks).
"""
from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
import re
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

from armctl.commands import COMMANDS
from tests.doc_blocks import (
    CHECKED,
    DOCUMENTS,
    ROOT,
    all_blocks,
    command_of,
    commands,
    console_steps,
)

BLOCKS = all_blocks()
PYTHON_RUN = [b for b in BLOCKS if b.lang == "python" and b.kind == "run"]
SHELL = [b for b in BLOCKS if b.lang in ("sh", "console")]


def _ids(block):
    return block.where


def test_the_documents_are_there():
    names = {p.name for p in DOCUMENTS}
    assert {"README.md", "architecture.md", "contributing.md", "performance.md",
            "guarantees.md"} <= names


@pytest.mark.parametrize("block", [b for b in BLOCKS if b.lang in CHECKED], ids=_ids)
def test_every_code_block_says_how_it_is_checked(block):
    assert block.kind is not None, (
        f"{block.where}: a {block.lang} block needs a marker on the line before its fence "
        "(<!-- check: run | short | file | excerpt PATH | skip REASON -->; tests/doc_blocks.py)")
    allowed = {"python": ("run", "file", "excerpt", "skip"), "sh": ("run", "short", "skip"),
               "console": ("run", "skip")}[block.lang]
    assert block.kind in allowed, f"{block.where}: '{block.kind}' is not for {block.lang} blocks"
    if block.kind == "skip":
        assert len(block.argument.split()) >= 3, f"{block.where}: say why it is skipped"
    if block.kind == "excerpt":
        source = ROOT / block.argument
        assert source.is_file(), f"{block.where}: no file {block.argument}"
        lines = set(source.read_text().splitlines())
        for line in block.text.splitlines():
            assert line in lines, f"{block.where}: not a line of {block.argument}: {line!r}"
    if block.kind == "file":
        assert re.match(r"# [\w/.]+\.py\n", block.text), \
            f"{block.where}: a file block starts with '# PATH'"


def test_no_command_hides_in_an_indented_block():
    """Commands are shown in fenced blocks (which are checked), not in indented ones."""
    pattern = re.compile(r"^ {4,}(\$ |python -m |armctl |make )")
    for path in DOCUMENTS:
        fenced = False
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if line.startswith("```"):
                fenced = not fenced
            assert fenced or not pattern.match(line), \
                f"{path.relative_to(ROOT)}:{number}: a command in an indented block: {line.strip()}"


@pytest.fixture(scope="module")
def python_env(tmp_path_factory):
    return tmp_path_factory.mktemp("doc-cache")


@pytest.mark.parametrize("block", PYTHON_RUN, ids=_ids)
def test_python_block_runs_as_shown(block, python_env, tmp_path, monkeypatch):
    """Executed as written, from an empty folder; its ``# out:`` lines are what it prints."""
    monkeypatch.setenv("ARMCTL_CACHE", str(python_env))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(block.text, block.where, "exec"), {"__name__": "__doc_block__"})
    expected = [line[len("# out:"):] for line in block.text.splitlines()
                if line.startswith("# out:")]
    if expected:
        assert " ".join(printed.getvalue().split()) == " ".join(" ".join(expected).split()), \
            f"{block.where} printed {printed.getvalue()!r}"


# --- the commands shown exist, with the options shown -------------------------------------

def _code_spans(path: Path) -> list[tuple[int, str]]:
    """``(line, text)`` of every inline code span outside fenced blocks (a span may run over
    a line break, which becomes a space)."""
    lines, fenced = [], False
    for line in path.read_text().splitlines():
        if line.startswith("```"):
            fenced = not fenced
            lines.append("")
        else:
            lines.append("" if fenced else line)
    text = "\n".join(lines)
    return [(text[:m.start()].count("\n") + 1, " ".join(m.group(1).split()))
            for m in re.finditer(r"`([^`]+)`", text)]


def _inline_commands(path: Path) -> list[tuple[int, str]]:
    """``(line, command)`` of the inline code spans that show a command."""
    return [(n, s) for n, s in _code_spans(path) if re.match(r"(python -m |armctl |make )", s)]


def _shown_commands():
    out = []
    for block in SHELL:
        lines = commands(block.text) if block.lang == "sh" else \
            [c for c, _ in console_steps(block.text)]
        out += [(block.where, line) for line in lines]
    for path in DOCUMENTS:
        out += [(f"{path.relative_to(ROOT)}:{n}", c) for n, c in _inline_commands(path)]
    return out


SHOWN = _shown_commands()


def _example_commands() -> set:
    """The commands docs/contributing.md adds in its example (they exist only in the copy
    of the tree that tests/test_contributing.py makes)."""
    from tests.doc_blocks import blocks

    found = set()
    for block in blocks(ROOT / "docs" / "contributing.md"):
        if block.kind == "file" and block.text.startswith("# armctl/commands.py"):
            found |= set(re.findall(r'^\s*"([\w-]+)": Command\(', block.text, flags=re.M))
    return found


EXAMPLES = _example_commands()


def _placeholder(word: str) -> bool:
    """``NAME``, ``COMMAND``, ``sim.X``: a word that stands for one (upper case)."""
    return any(part.isupper() and part.isalpha() for part in re.split(r"[./]", word))


@lru_cache(maxsize=None)
def _make_targets() -> frozenset:
    text = (ROOT / "Makefile").read_text()
    targets = set(re.findall(r"^([\w-]+):", text, flags=re.M))
    return frozenset(targets | {n for n, c in COMMANDS.items() if c.make})


@lru_cache(maxsize=None)
def _help(kind: str, name: str) -> str:
    """The ``--help`` text of a command (run in process: the help path starts nothing)."""
    module = COMMANDS[name].module if kind == "armctl" else name
    if kind == "module" and not name.startswith(("sim.", "derive", "armctl")):
        module = name
    main = importlib.import_module(module).main
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        try:
            main(["--help"])
        except SystemExit:
            pass
    return out.getvalue()


def _flags(args: list[str]) -> list[str]:
    return [a.split("=", 1)[0] for a in args if re.match(r"^--[a-z][\w-]*", a)]


@pytest.mark.parametrize("where, line", SHOWN, ids=[f"{w} {c[:40]}" for w, c in SHOWN])
def test_shown_command_exists_with_its_options(where, line):
    what = command_of(line)
    if what is None:
        return
    kind, name, args = what
    if _placeholder(name) or name.removeprefix("sim.") in EXAMPLES:
        return  # armctl COMMAND, python -m sim.NAME; the contributing page's example
    if kind == "make":
        assert name in _make_targets(), f"{where}: no make target {name!r}: {line}"
        return
    if kind == "script":
        assert (ROOT / name).is_file(), f"{where}: no file {name}"
        return
    if kind == "armctl":
        if name.startswith("-"):
            return  # armctl --help, --version
        assert name in COMMANDS, f"{where}: no armctl command {name!r}"
    else:
        assert importlib.util.find_spec(name) is not None, f"{where}: no module {name}"
        if not (name.startswith("sim.") or name == "derive"):
            return
        if name.startswith("sim."):
            name = next((n for n, c in COMMANDS.items() if c.shim == name), None)
            assert name is not None, f"{where}: {what[1]} is no command's shim"
        else:
            name = "derive"
        kind = "armctl"
    text = _help(kind, name)
    for flag in _flags(args):
        assert re.search(rf"(^|[\s,\[]){re.escape(flag)}\b", text), \
            f"{where}: `{name} --help` lists no {flag}: {line}"


# --- links and the paths and modules named -----------------------------------------------

def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", lambda m: "_" if m.group() == "_" else "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


@lru_cache(maxsize=None)
def _anchors(path: Path) -> frozenset:
    found, fenced = set(), False
    for line in path.read_text().splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced and line.startswith("#"):
            found.add(_slug(line.lstrip("#")))
    return frozenset(found)


def _links(path: Path):
    fenced = False
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced:
            for target in re.findall(r"\]\(([^)\s]+)\)", line):
                yield number, target


LINKS = [(p, n, t) for p in DOCUMENTS for n, t in _links(p)]


@pytest.mark.parametrize("path, number, target", LINKS,
                         ids=[f"{p.name}:{n} {t}" for p, n, t in LINKS])
def test_relative_links_resolve(path, number, target):
    if re.match(r"^[a-z]+:", target):
        return  # https:, mailto:
    file, _, anchor = target.partition("#")
    resolved = (path.parent / file).resolve() if file else path
    assert resolved.exists(), f"{path.name}:{number}: no {file}"
    if anchor and resolved.suffix == ".md":
        assert anchor in _anchors(resolved), f"{path.name}:{number}: no heading #{anchor} in {file}"


_PATH = re.compile(r"^(sim|derive|armctl|bench|tests|generated|models|profiles|examples|docs)"
                   r"/[\w./-]*$")
_MODULE = re.compile(r"^(sim|derive|armctl|bench)(\.\w+)+$")


def _spans():
    for path in DOCUMENTS:
        for number, span in _code_spans(path):
            if " " not in span:
                yield path, number, span.rstrip(",.;:")


SPANS = [(p, n, s) for p, n, s in _spans() if _PATH.match(s) or _MODULE.match(s)]


@pytest.mark.parametrize("path, number, span", SPANS,
                         ids=[f"{p.name}:{n} {s}" for p, n, s in SPANS])
def test_named_paths_and_modules_exist(path, number, span):
    """A file path or dotted module the prose names in inline code is in the tree (a
    placeholder such as ``generated/NAME/`` is not checked)."""
    if _placeholder(span):
        return
    if _PATH.match(span):
        assert (ROOT / span).exists(), f"{path.name}:{number}: no {span} in the tree"
        return
    parts = span.split(".")
    for cut in range(len(parts), 0, -1):
        name = ".".join(parts[:cut])
        try:
            found = importlib.util.find_spec(name) is not None
        except ModuleNotFoundError:
            found = False
        if found:
            obj = importlib.import_module(name)
            for attr in parts[cut:]:
                assert hasattr(obj, attr), f"{path.name}:{number}: {name} has no {attr} ({span})"
                obj = getattr(obj, attr)
            return
    raise AssertionError(f"{path.name}:{number}: no module {span}")


def test_docs_check_lists_its_blocks():
    """``python -m tests.doc_blocks --list`` (what ``make docs-check`` would run) parses."""
    done = subprocess.run([sys.executable, "-m", "tests.doc_blocks", "--list"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "README.md" in done.stdout


def test_the_architecture_page_states_the_allowed_imports():
    """docs/architecture.md's table of layers is tests/test_architecture.py's ALLOWED."""
    from tests.test_architecture import ALLOWED

    text = (ROOT / "docs" / "architecture.md").read_text()
    table = text.split("| layer | may import |", 1)[1].split("\n\n", 1)[0]
    rows = {}
    for line in table.strip().splitlines()[1:]:
        layer, allowed = (cell.strip() for cell in line.strip("|").split("|"))
        rows[layer.strip("`")] = set(re.findall(r"`([\w.]+)`", allowed)) - {"sim"}
    assert rows == ALLOWED

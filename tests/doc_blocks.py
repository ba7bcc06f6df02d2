"""The code shown in README.md and docs/*.md, found, classified and run.

A fenced block of ``python``, ``sh`` or ``console`` carries a marker, an HTML comment on the
line just before its opening fence (GitHub does not show it), that says how it is checked:

=============================  ===========================================================
``<!-- check: run -->``        run as shown: a ``python`` block by ``tests/test_docs.py``,
                               a ``sh`` or ``console`` block by ``make docs-check``
``<!-- check: short -->``      a ``sh`` block run by ``make docs-check`` with the study
                               commands shortened (:data:`SHORT` is appended to each)
``<!-- check: file -->``       a ``python`` file whose first line ``# PATH`` names where
                               ``tests/test_contributing.py`` writes it, in a copy of the
                               tree, before running it through the commands
``<!-- check: excerpt PATH -->``  every line of the block is a line of ``PATH``
``<!-- check: skip REASON -->``  not run; ``REASON`` says why and what checks it instead
=============================  ===========================================================

A ``python`` block may end with ``# out: ...`` lines: what it prints, compared with its
output (runs of spaces are one space). In a ``console`` block each ``$ COMMAND`` line is
followed by the output it must print (stdout and stderr together); a line ending in ``…``
matches any line that starts with the text before it. Blocks of any other language (``text``
for output and pictures) are not checked. ``tests/test_docs.py`` checks that every block
that needs a marker has one, that the commands shown (in blocks and in inline code) name
commands, modules and make targets that exist, with options their ``--help`` lists, and
that links resolve.

``python -m tests.doc_blocks`` (what ``make docs-check`` runs) runs every ``sh`` and
``console`` block marked ``run`` or ``short``, in document order, in a temporary copy of the
tree with its own engine cache, and exits 1 if one fails.
"""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The documents whose blocks are checked, in the order ``make docs-check`` runs them.
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
#: Languages whose blocks need a marker.
CHECKED = ("python", "sh", "console")
MARKER = re.compile(r"^<!-- check: (run|short|file|excerpt|skip)\b\s*(.*?)\s*-->$")
#: What ``short`` appends to each study command (a few steps instead of minutes).
SHORT = {
    "compare": "--duration 0.5 --dt 1e-3",
    "robustness": "--samples 4 --duration 0.5 --dt 1e-3",
    "tune": "--maxiter 1 --popsize 1 --samples 2 --duration 0.5 --dt 1e-3",
    "hardware": "--duration 0.5 --dt 1e-3",
    "readings": "--horizons 0.5 1 --dt 1e-3",
}
TIMEOUT = 900  # s, per block


@dataclass(frozen=True)
class Block:
    """One fenced block: where it is, its language, its text and its marker."""

    path: Path
    line: int  # of the opening fence, 1-based
    lang: str
    text: str
    kind: str | None  # run, short, file, excerpt, skip, or None (no marker)
    argument: str  # the excerpt's path, the skip's reason

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def blocks(path: Path) -> list[Block]:
    """The fenced blocks of ``path`` (fences at the start of a line)."""
    lines = path.read_text().splitlines()
    found, i = [], 0
    while i < len(lines):
        opening = re.match(r"^```(\S*)", lines[i])
        if not opening:
            i += 1
            continue
        end = next((j for j in range(i + 1, len(lines)) if lines[j].startswith("```")), None)
        if end is None:
            raise ValueError(f"{path}:{i + 1}: a fence that is never closed")
        before = next((lines[j] for j in range(i - 1, -1, -1) if lines[j].strip()), "")
        marker = MARKER.match(before.strip())
        found.append(Block(path, i + 1, opening.group(1), "\n".join(lines[i + 1:end]) + "\n",
                           marker.group(1) if marker else None,
                           marker.group(2) if marker else ""))
        i = end + 1
    return found


def all_blocks() -> list[Block]:
    return [b for path in DOCUMENTS for b in blocks(path)]


def commands(text: str) -> list[str]:
    """The command lines of a ``sh`` block: continuation lines joined, comments and blank
    lines left out (a comment is ``#`` after whitespace, or a whole line)."""
    out, pending = [], ""
    for raw in text.splitlines():
        line = pending + raw
        if line.rstrip().endswith("\\"):
            pending = line.rstrip()[:-1] + " "
            continue
        pending = ""
        code = strip_comment(line).strip()
        if code:
            out.append(code)
    return out


def strip_comment(line: str) -> str:
    """``line`` without a trailing ``# comment`` (outside quotes)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip()
    return line


def console_steps(text: str) -> list[tuple[str, list[str]]]:
    """``[(command, expected output lines), ...]`` of a ``console`` block."""
    steps: list[tuple[str, list[str]]] = []
    for line in text.splitlines():
        if line.startswith("$ "):
            steps.append((line[2:], []))
        elif steps:
            steps[-1][1].append(line)
        elif line.strip():
            raise ValueError(f"output before the first '$ ' command: {line!r}")
    return steps


def output_matches(expected: list[str], got: str) -> bool:
    """Whether ``got`` is ``expected`` line for line (``…`` at the end: a prefix)."""
    lines = got.rstrip("\n").splitlines()
    want = [e for e in expected if e.strip()]
    if len(lines) != len(want):
        return False
    for e, g in zip(want, lines):
        if e.endswith("…"):
            if not g.startswith(e[:-1].rstrip()):
                return False
        elif " ".join(e.split()) != " ".join(g.split()):
            return False
    return True


def command_of(line: str) -> tuple[str, str, list[str]] | None:
    """What a command line runs: ``("armctl" | "module" | "make" | "script", name, args)``
    for ``armctl NAME``, ``python -m MODULE`` (``python -m armctl NAME`` is ``armctl``),
    ``make TARGET`` and ``python FILE``, after ``time``, ``/usr/bin/time -v`` or
    ``VAR=value`` prefixes; None for anything else (``cd``, ``pip``, ``dask``, ...)."""
    try:
        words = shlex.split(line)
    except ValueError:
        words = line.split()
    while words and (words[0] in ("time", "/usr/bin/time", "-v") or re.match(r"^\w+=", words[0])):
        words = words[1:]
    if not words:
        return None
    head, rest = words[0], words[1:]
    if head.endswith("armctl") and rest:
        return "armctl", rest[0], rest[1:]
    if head == "make":
        targets = [w for w in rest if not w.startswith("-") and "=" not in w]
        return ("make", targets[0], rest) if targets else ("make", "help", rest)
    if head.startswith("python") and rest:
        if rest[0] == "-m" and len(rest) > 1:
            if rest[1] == "armctl" and len(rest) > 2:
                return "armctl", rest[2], rest[3:]
            return "module", rest[1], rest[2:]
        if rest[0].endswith(".py"):
            return "script", rest[0], rest[1:]
    return None


def study_of(line: str) -> str | None:
    """The study a command line runs (a key of :data:`SHORT`), or None."""
    from armctl.commands import COMMANDS

    what = command_of(line)
    if what is None:
        return None
    kind, name, _ = what
    if kind == "module" and name.startswith("sim."):
        name = next((n for n, c in COMMANDS.items() if c.shim == name), None)
    return name if kind in ("armctl", "module", "make") and name in SHORT else None


def runnable(line: str, short: bool) -> str:
    """The command line as ``make docs-check`` runs it: ``make`` never reinstalls the venv
    (``-o .venv/.installed``), and with ``short`` a study gets :data:`SHORT` (``make NAME``
    through ``ARGS``)."""
    code = strip_comment(line)
    what = command_of(code)
    study = study_of(code) if short else None
    if what and what[0] == "make":
        code = re.sub(r"\bmake\b", "make -o .venv/.installed", code, count=1)
        if study:
            code += f' ARGS="{SHORT[study]}"'
    elif study:
        code += " " + SHORT[study]
    return code


def script_of(block: Block) -> str:
    """The bash script ``make docs-check`` runs for a ``sh`` block."""
    short = block.kind == "short"
    return "set -euo pipefail\n" + "\n".join(runnable(c, short) for c in commands(block.text)) + "\n"


def _copy_tree(dest: Path) -> None:
    """The files git knows of (tracked, or new and not ignored), copied to ``dest``, with
    ``.venv`` linked to this interpreter's environment."""
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                            cwd=ROOT, capture_output=True, check=True).stdout.split(b"\0")
    for name in filter(None, (n.decode() for n in listed)):
        source = ROOT / name
        if source.is_symlink() or not source.is_file():
            continue  # .venv, or a file deleted but not yet staged
        target = dest / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, target)
    (dest / ".venv").symlink_to(Path(sys.prefix))


def _environment(tree: Path, cache: Path) -> dict:
    bin_dir = str(Path(sys.executable).parent)
    return {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", ""),
            "PYTHONPATH": str(tree), "ARMCTL_CACHE": str(cache), "MPLBACKEND": "Agg"}


def run_block(block: Block, tree: Path, env: dict) -> tuple[bool, str]:
    """Run a ``sh`` or ``console`` block in ``tree``; ``(passed, what to show)``."""
    if block.lang == "sh":
        script = script_of(block)
        done = subprocess.run(["bash", "-c", script], cwd=tree, env=env, capture_output=True,
                              text=True, timeout=TIMEOUT)
        tail = (done.stdout + done.stderr).strip().splitlines()[-15:]
        return done.returncode == 0, script + "\n".join(tail)
    report = []
    for command, expected in console_steps(block.text):
        done = subprocess.run(["bash", "-c", runnable(command, False)], cwd=tree, env=env,
                              capture_output=True, text=True, timeout=TIMEOUT)
        got = done.stdout + done.stderr
        if not output_matches(expected, got):
            return False, f"$ {command}\nexpected:\n" + "\n".join(expected) + f"\ngot:\n{got}"
        report.append(f"$ {command}")
    return True, "\n".join(report)


def main(argv=None) -> int:
    """Run every ``sh`` and ``console`` block marked ``run`` or ``short``; 0 if all pass."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m tests.doc_blocks", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--list", action="store_true", help="list the blocks, run nothing")
    parser.add_argument("--keep", action="store_true", help="keep the temporary tree")
    args = parser.parse_args(argv)
    chosen = [b for b in all_blocks() if b.lang in ("sh", "console") and b.kind in ("run", "short")]
    if args.list:
        for b in all_blocks():
            if b.lang in CHECKED:
                print(f"{b.where:28s} {b.lang:8s} {b.kind} {b.argument}".rstrip())
        return 0
    work = Path(tempfile.mkdtemp(prefix="armctl-docs-check-"))
    tree, cache = work / "tree", work / "cache"
    failed = []
    try:
        _copy_tree(tree)
        env = _environment(tree, cache)
        for block in chosen:
            start = time.perf_counter()
            try:
                passed, shown = run_block(block, tree, env)
            except subprocess.TimeoutExpired:
                passed, shown = False, f"timed out after {TIMEOUT} s"
            seconds = time.perf_counter() - start
            print(f"{'ok  ' if passed else 'FAIL'} {block.where} ({block.lang}, {block.kind}, "
                  f"{seconds:.1f} s)", flush=True)
            if not passed:
                failed.append(block)
                print("    " + shown.replace("\n", "\n    "), flush=True)
    finally:
        if args.keep:
            print(f"tree kept in {tree}")
        else:
            shutil.rmtree(work, ignore_errors=True)
    print(f"{len(chosen) - len(failed)} of {len(chosen)} blocks ran as shown"
          + (f"; failed: {', '.join(b.where for b in failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())

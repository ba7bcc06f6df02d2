"""docs/contributing.md, followed literally in a copy of the tree: its controller file runs in
compare, robustness and hardware; its study's files and its one entry in armctl/commands.py
make a command that ``armctl NAME`` runs and that passes the architecture test."""
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.doc_blocks import Block, blocks

REPO = Path(__file__).resolve().parent.parent
PAGE = REPO / "docs" / "contributing.md"
SHORT = ["--duration", "0.5", "--dt", "1e-3"]


def _section(title: str) -> list[Block]:
    """The blocks of the page's section ``## title``, in order."""
    text = PAGE.read_text()
    start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 1)
    first, last = text[:start].count("\n") + 1, text[:end].count("\n") + 1 if end > 0 else 10 ** 9
    return [b for b in blocks(PAGE) if first <= b.line <= last]


def _files(section: list[Block]) -> list[tuple[str, str]]:
    """``(relative path, text)`` of the section's file blocks, in order."""
    out = []
    for b in section:
        if b.kind == "file":
            first, rest = b.text.split("\n", 1)
            out.append((first[2:].strip(), rest if first.startswith("# armctl/") else b.text))
    return out


def _add_command_entries(path: Path, lines: str) -> None:
    """Insert ``lines`` at the end of ``COMMANDS = {...}`` in ``armctl/commands.py``."""
    text = path.read_text().splitlines(keepends=True)
    start = next(i for i, line in enumerate(text) if line.startswith("COMMANDS = {"))
    end = next(i for i in range(start, len(text)) if text[i].startswith("}"))
    path.write_text("".join(text[:end]) + lines + "".join(text[end:]))


CONTROLLER = _files(_section("Adding a controller"))
STUDY_SECTION = _section("Adding a study")
STUDY = _files(STUDY_SECTION)


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    """A copy of the package (armctl, derive, sim, generated and the architecture test) with
    the page's files written into it as the page says."""
    root = tmp_path_factory.mktemp("tree")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for folder in ("armctl", "derive", "sim", "generated"):
        shutil.copytree(REPO / folder, root / folder, ignore=ignore)
    (root / "tests").mkdir()
    shutil.copy2(REPO / "tests" / "test_architecture.py", root / "tests" / "test_architecture.py")
    for relative, text in CONTROLLER + STUDY:
        target = root / relative
        if relative == "armctl/commands.py":
            _add_command_entries(target, text)
        else:
            assert not target.exists(), f"{relative} is already in the tree"
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(text)
    return root


def _run(root: Path, args: list[str], timeout: int = 600) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(root), "ARMCTL_CACHE": str(root / "cache"),
           "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, *args], cwd=root, env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_the_page_holds_one_controller_and_one_study():
    assert [p for p, _ in CONTROLLER] == ["sim/controllers/pd.py"]
    paths = [p for p, _ in STUDY]
    study = {p for p in paths if p.startswith("sim/studies/")}
    assert {Path(p).name for p in study} == {"__init__.py", "spec.py", "run.py", "result.py",
                                              "report.py"}
    assert "armctl/commands.py" in paths and any(p.startswith("sim/cli/") for p in paths)
    for relative in paths:
        if relative != "armctl/commands.py":
            assert not (REPO / relative).exists(), f"the page's {relative} must not be in the tree"


def _controller_name() -> str:
    return re.search(r'ControllerSpec\(name="(\w+)"', CONTROLLER[0][1]).group(1)


def test_compare_runs_the_new_controller(tree):
    name = _controller_name()
    done = _run(tree, ["-m", "armctl", "compare", "--controller", name, *SHORT, "--no-plots",
                       "--out", "out"])
    assert done.returncode == 0, done.stderr
    data = json.loads((tree / "out" / "results.json").read_text())
    runs = [r for r in data["runs"] if r["controller"] == name]
    assert len(runs) == 3 and all(r["error"] is None and r["mse"] for r in runs)


def test_robustness_runs_the_new_controller(tree):
    name = _controller_name()
    done = _run(tree, ["-m", "armctl", "robustness", "--controller", name, "--samples", "2",
                       *SHORT, "--no-plots", "--out", "rob"])
    assert done.returncode == 0, done.stderr
    data = json.loads((tree / "rob" / "robustness.json").read_text())
    assert set(data["runs"]) == {name} and len(data["runs"][name]["I"]) == 2


def test_hardware_runs_the_new_controller(tree):
    """The new law takes part in every sweep of `armctl hardware` (no profiles in the copy)."""
    name = _controller_name()
    done = _run(tree, ["-m", "armctl", "hardware", "--controller", name, "lqrt", *SHORT,
                       "--no-plots", "--out", "hw", "--profiles", "--torque-factors", "1.5",
                       "--periods", "2e-3", "--delays", "1", "--encoder-bits", "12"])
    assert done.returncode == 0, done.stderr
    data = json.loads((tree / "hw" / "hardware.json").read_text())
    assert data["config"]["controllers"] == [name, "lqrt"]
    for sweep in data["sweeps"].values():
        for point in sweep["points"]:
            assert not point["summary"]["paper"][name]["diverged"], point["label"]


def _study_command() -> list[str]:
    """The page's ``armctl NAME ...`` line, as words."""
    (shown,) = [b for b in STUDY_SECTION if b.lang == "sh"]
    (line,) = [s for s in shown.text.splitlines() if s.startswith("armctl ")]
    return shlex.split(line)


def test_the_new_study_runs_through_armctl(tree):
    words = _study_command()
    name, out = words[1], words[words.index("--out") + 1]
    done = _run(tree, ["-m", "armctl", *words[1:], *SHORT])
    assert done.returncode == 0, done.stderr
    data = json.loads((tree / out / f"{name}.json").read_text())
    payloads = [float(v) for v in words[words.index("--payloads") + 1:words.index("--out")]]
    assert data["config"]["payloads"] == payloads
    assert [(r["controller"], r["payload"]) for r in data["runs"]] == \
        [(c, m) for c in ("ismc", "oismc", "lqrt") for m in payloads]
    assert all(r["mse"] and r["eci_total"] > 0 for r in data["runs"])
    assert "ismc" in done.stdout and f"results: {out}/{name}.json" in done.stdout
    listed = _run(tree, ["-m", "armctl", "--help"])
    assert name in listed.stdout
    bad = _run(tree, ["-m", "armctl", name, "--payloads", "-1"])
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "--payloads" in bad.stderr


def test_the_new_study_and_controller_pass_the_architecture_test(tree):
    done = _run(tree, ["-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/test_architecture.py"])
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "payload" in {Path(p).parent.name for p, _ in STUDY}

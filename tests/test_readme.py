"""The README's examples run as written; its "Adding a controller" file works in a copy of the tree."""
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SHORT = ["--duration", "0.5", "--dt", "1e-3", "--no-plots"]


def readme_controller() -> tuple[str, str]:
    """``(relative path, source)`` of the one fenced python block that starts with a path."""
    text = (REPO / "README.md").read_text()
    section = text.split("## Adding a controller", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    files = [b for b in blocks if re.match(r"# sim/controllers/\w+\.py\n", b)]
    assert len(files) == 1, "the section holds exactly one controller file"
    return files[0].splitlines()[0][2:], files[0]


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    """A copy of the package with the README's file added, and the controller's name."""
    root = tmp_path_factory.mktemp("tree")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for folder in ("sim", "generated"):
        shutil.copytree(REPO / folder, root / folder, ignore=ignore)
    relative, source = readme_controller()
    (root / relative).write_text(source)
    name = re.search(r'ControllerSpec\(name="(\w+)"', source).group(1)
    return root, name


def _run(root: Path, module: str, args: list[str]) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(root), "ARMCTL_CACHE": str(root / "cache")}
    return subprocess.run([sys.executable, "-m", module, *args], cwd=root, env=env,
                          capture_output=True, text=True, timeout=600)


def test_the_file_is_new(tree):
    relative, _ = readme_controller()
    assert not (REPO / relative).exists(), "the README's example must not be part of the tree"


def test_compare_runs_the_new_controller(tree):
    root, name = tree
    done = _run(root, "sim.compare", ["--controller", name, *SHORT, "--out", "out"])
    assert done.returncode == 0, done.stderr
    data = json.loads((root / "out" / "results.json").read_text())
    runs = [r for r in data["runs"] if r["controller"] == name]
    assert len(runs) == 3 and all(r["error"] is None and r["mse"] for r in runs)


def test_robustness_runs_the_new_controller(tree):
    root, name = tree
    done = _run(root, "sim.robustness", ["--controller", name, "--samples", "2", *SHORT,
                                         "--out", "rob"])
    assert done.returncode == 0, done.stderr
    data = json.loads((root / "rob" / "robustness.json").read_text())
    assert set(data["runs"]) == {name} and len(data["runs"][name]["I"]) == 2


def test_hardware_runs_the_new_controller(tree):
    """The new law takes part in every sweep of `sim.hardware` (no profiles in the copy)."""
    root, name = tree
    done = _run(root, "sim.hardware", ["--controller", name, "lqrt", *SHORT, "--out", "hw",
                                       "--profiles", "--torque-factors", "1.5", "--periods",
                                       "2e-3", "--delays", "1", "--encoder-bits", "12"])
    assert done.returncode == 0, done.stderr
    data = json.loads((root / "hw" / "hardware.json").read_text())
    assert data["config"]["controllers"] == [name, "lqrt"]
    for sweep in data["sweeps"].values():
        for point in sweep["points"]:
            assert not point["summary"]["paper"][name]["diverged"], point["label"]


def test_usage_example_runs(tmp_path, monkeypatch):
    """The python block of the Conventions section, executed as written."""
    monkeypatch.setenv("ARMCTL_CACHE", str(tmp_path))
    text = (REPO / "README.md").read_text()
    section = text.split("## Conventions", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    assert namespace["traj"].status.completed

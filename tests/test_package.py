"""armctl as a user installs it: the wheel, a fresh venv, the study run from an empty folder.

The wheel is built from a copy of the source tree (nothing is written into the checkout)
with the setuptools of the test environment, and installed by pip, with its dependency
resolution, into a new venv. So that no network is needed, the dependencies already
installed here are linked into that venv first (pip then finds every pin satisfied and
fetches nothing); the armctl under test is only the wheel's.
"""
from __future__ import annotations

import email
import os
import shutil
import stat
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from importlib.metadata import distribution
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

REPO = Path(__file__).resolve().parent.parent
SHORT = ["--duration", "0.5", "--dt", "1e-3"]
SKIP = shutil.ignore_patterns(".git", ".venv", "__pycache__", "*.pyc", "build", "dist", "*.egg-info",
                              ".cache", ".pytest_cache", "results", "*.so")


def _source_packages() -> set[str]:
    """Every folder with an ``__init__.py`` under the installed top-level packages."""
    found = set()
    for top in ("armctl", "derive", "sim"):
        for init in (REPO / top).rglob("__init__.py"):
            found.add(".".join(init.parent.relative_to(REPO).parts))
    return found


def test_package_list_names_every_package():
    config = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert set(config["packages"]) == _source_packages() | {"sim.generated", "sim.profiles"}
    assert config["package-dir"] == {"sim.generated": "generated", "sim.profiles": "profiles"}


def _requirements(wheel: Path) -> list[Requirement]:
    with zipfile.ZipFile(wheel) as archive:
        name = next(n for n in archive.namelist() if n.endswith(".dist-info/METADATA"))
        metadata = email.message_from_bytes(archive.read(name))
    return [Requirement(r) for r in metadata.get_all("Requires-Dist")]


def _dependency_closure(requirements: list[Requirement]) -> list:
    """The installed distributions these requirements need, recursively (no extras)."""
    seen, todo, out = set(), list(requirements), []
    while todo:
        req = todo.pop()
        if req.marker is not None and not req.marker.evaluate({"extra": ""}):
            continue
        key = canonicalize_name(req.name)
        if key in seen:
            continue
        seen.add(key)
        dist = distribution(req.name)
        out.append(dist)
        todo.extend(Requirement(r) for r in dist.requires or [])
    return out


def _link_dependencies(dists: list, target: Path) -> None:
    """Link each distribution's top-level entries of this site-packages into ``target``."""
    here = Path(sysconfig.get_paths()["purelib"])
    for dist in dists:
        tops = {Path(f).parts[0] for f in dist.files or [] if not str(f).startswith("..")}
        for top in sorted(tops - {"__pycache__"}):
            if (here / top).exists() and not (target / top).exists():
                (target / top).symlink_to(here / top)


def _files(root: Path) -> set[str]:
    return {str(Path(d, f).relative_to(root)) for d, _, fs in os.walk(root, followlinks=True) for f in fs}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """``(venv, wheel)``: the wheel built from a copy of the tree, installed in a new venv."""
    root = tmp_path_factory.mktemp("package")
    source = root / "source"
    shutil.copytree(REPO, source, ignore=SKIP)
    dist = root / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "--no-index", "-q", "-w", str(dist), str(source)], check=True,
                   capture_output=True, text=True)
    (wheel,) = dist.glob("armctl-*.whl")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    site = Path(subprocess.run([str(venv / "bin" / "python"), "-c",
                                "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    _link_dependencies(_dependency_closure(_requirements(wheel)), site)
    done = subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"),
                           "install", "--no-index", "--no-cache-dir", str(wheel)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr  # --no-index: every pin was there
    clean = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    where = subprocess.run([str(venv / "bin" / "python"), "-c", "import sim; print(sim.__file__)"],
                           cwd=root, capture_output=True, text=True, check=True, env=clean).stdout
    assert where.startswith(str(site)), where  # the wheel's sim, not the checkout's
    return venv, wheel, site


def _run(venv: Path, args: list[str], cwd: Path, home: Path) -> subprocess.CompletedProcess:
    """``armctl ARGS`` of the venv in ``cwd`` under umask 022, with its own home and caches."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("ARMCTL", "XDG", "PYTHON"))}
    env.update(HOME=str(home), XDG_CACHE_HOME=str(home / "xdg-cache"), MPLCONFIGDIR=str(home / "mpl"),
               PATH=f"{venv / 'bin'}:{env['PATH']}")
    return subprocess.run(["armctl", *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=600, preexec_fn=lambda: os.umask(0o022))


def test_wheel_holds_the_library_its_data_and_nothing_else(installed):
    _, wheel, _ = installed
    version = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]
    info = f"armctl-{version}.dist-info"
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {n.split("/")[0] for n in names} == {"armctl", "derive", "sim", info}  # no bench, tests
    for py in [p for top in ("armctl", "derive", "sim") for p in (REPO / top).rglob("*.py")]:
        assert str(py.relative_to(REPO)) in names, py
    for model in ("arm2", "arm3"):
        for file in (REPO / "generated" / model).iterdir():
            assert f"sim/generated/{model}/{file.name}" in names
    assert {"sim/studies/paper/data/paper_tables.json", "sim/animation/player.html"} <= names
    for profile in (REPO / "profiles").glob("*.toml"):
        assert f"sim/profiles/{profile.name}" in names
    entry_points = zipfile.ZipFile(wheel).read(f"{info}/entry_points.txt").decode()
    assert "armctl = armctl.cli:run" in entry_points


@pytest.mark.package
def test_study_animation_and_derive_from_an_empty_folder(installed, tmp_path):
    venv, _, site = installed
    before = _files(site)
    work, home = tmp_path / "work", tmp_path / "home"
    work.mkdir()
    home.mkdir()

    done = _run(venv, ["compare", "--out", "res", *SHORT], work, home)
    assert done.returncode == 0, done.stderr
    assert "report: res/report.html" in done.stdout
    done = _run(venv, ["animate", "res/trajectories/I_ismc.npz", "--out", "arm.gif"], work, home)
    assert done.returncode == 0, done.stderr
    done = _run(venv, ["derive", "--links", "2", "--quiet"], work, home)
    assert done.returncode == 2 and "argument --out: required outside a source checkout" in done.stderr
    done = _run(venv, ["derive", "--links", "2", "--out", "models/arm2"], work, home)
    assert done.returncode == 0, done.stderr

    for name in ("results.json", "report.html", "arm_case1.gif", "fig5_case1_step_response.png",
                 "trajectories/I_ismc.npz"):
        assert (work / "res" / name).is_file(), name
    # the derived model equals the one shipped in the wheel
    for file in (REPO / "generated" / "arm2").iterdir():
        assert (work / "models" / "arm2" / file.name).read_bytes() == file.read_bytes(), file.name
    written = [p for p in work.rglob("*")]
    for path in written:
        mode = stat.S_IMODE(path.stat().st_mode)
        assert mode == (0o755 if path.is_dir() else 0o644), f"{path}: {oct(mode)}"
    cache = home / "xdg-cache" / "armctl"
    entries = list(cache.iterdir())
    assert any(p.suffix == ".so" for p in entries)
    assert all(stat.S_IMODE(p.stat().st_mode) & 0o044 == 0o044 for p in entries)
    assert _files(site) == before, "running armctl wrote into site-packages"

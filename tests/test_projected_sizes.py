"""The size a study says it will write is within a factor of 2 of what it writes (issue 24:
"about 19.4 MB" for 3.4 MB written, one 2 s run; 196 MB for 76 MB)."""
import contextlib
import io
import re

import pytest

from sim.compare import main as compare

_UNITS = {"B": 1, "kB": 1e3, "KB": 1e3, "MB": 1e6, "GB": 1e9, "TB": 1e12}


def _written(folder) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def _projected(text: str) -> float:
    value, unit = re.search(r"writing about ([\d.]+) (\w+) into", text).groups()
    return float(value) * _UNITS[unit]


@pytest.mark.parametrize("argv", [
    ["--duration", "0.5", "--dt", "1e-3"],  # figures, animation and page dominate
    ["--duration", "2", "--case", "I", "--controller", "ismc", "--no-plots"],  # one run's file
    ["--model", "arm3", "--duration", "1", "--dt", "1e-3", "--no-plots", "--reading", "paper",
     "ismc-inertia"],
], ids=["plots", "one-run", "arm3-two-readings"])
def test_projected_size_is_within_a_factor_of_2(argv, tmp_path):
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert compare([*argv, "--quiet", "--out", str(tmp_path / "out")]) == 0
    projected, written = _projected(text.getvalue()), _written(tmp_path / "out")
    assert written / 2 <= projected <= 2 * written, (projected, written)


@pytest.mark.parametrize("argv", [
    ["--samples", "4", "--duration", "0.2", "--dt", "1e-3", "--phi"],  # the figures dominate
    ["--samples", "64", "--duration", "0.2", "--dt", "1e-3", "--phi", "--no-plots"],  # the JSON
], ids=["plots", "json"])
def test_robustness_projected_size_is_within_a_factor_of_2(argv, tmp_path):
    from sim.robustness import main as robustness

    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        assert robustness([*argv, "--quiet", "--out", str(tmp_path / "out")]) == 0
    projected, written = _projected(text.getvalue()), _written(tmp_path / "out")
    assert written / 2 <= projected <= 2 * written, (projected, written)

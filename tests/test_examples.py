"""Every script in examples/ runs as a user would run it: from an empty folder."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.py"))


def test_there_is_a_tutorial():
    assert "tutorial.py" in [p.name for p in EXAMPLES]


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    env = {**os.environ, "ARMCTL_CACHE": str(tmp_path / "cache"), "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    written = {p.name for p in tmp_path.iterdir()} - {"cache"}
    assert written, "the example wrote nothing"
    for name in written:
        assert (tmp_path / name).stat().st_size > 10_000, name


def test_readme_shows_the_tutorial_as_it_is():
    """README.md's block marked ``<!-- check: excerpt examples/tutorial.py -->`` holds
    lines of the tutorial, as they are (tests/doc_blocks.py)."""
    from tests.doc_blocks import ROOT, blocks

    shown = [b for b in blocks(ROOT / "README.md")
             if b.kind == "excerpt" and b.argument == "examples/tutorial.py"]
    assert len(shown) == 1, "the README shows the tutorial once"
    tutorial = (EXAMPLES[0].parent / "tutorial.py").read_text().splitlines()
    for line in shown[0].text.splitlines():
        assert line in tutorial, line

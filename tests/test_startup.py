"""Command-line help loads no heavy library: CasADi, SciPy, python-control and matplotlib
wait until there is work (the time itself is measured by `make bench`)."""
import subprocess
import sys

import pytest

HEAVY = ("casadi", "scipy", "control", "matplotlib", "sympy")
PROBE = """
import sys
from {module} import main
try:
    main(["--help"])
except SystemExit:
    pass
print("HEAVY:" + ",".join(sorted(m for m in {heavy!r} if m in sys.modules)))
"""


@pytest.mark.parametrize("module", ["sim.compare", "sim.robustness", "sim.tune", "sim.hardware",
                                    "sim.readings", "sim.animate", "sim.report"])
def test_help_imports_no_heavy_library(module):
    done = subprocess.run([sys.executable, "-c", PROBE.format(module=module, heavy=HEAVY)],
                          capture_output=True, text=True, check=True)
    loaded = done.stdout.rsplit("HEAVY:", 1)[1].strip()
    assert loaded == "", f"{module} --help imported {loaded}"

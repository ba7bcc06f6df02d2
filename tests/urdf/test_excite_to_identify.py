"""The whole loop without a robot: ``armctl excite`` writes a scenario, ``armctl compare
--scenario`` runs it on UR5 (computed torque, 1 kHz), and ``armctl identify`` fits the
run's trajectory. The URDF made the data, so the identified model must predict the applied
torque as well as the URDF's values do (needs ``--scenario``, the scenario-file reader)."""
import json

import numpy as np
import pytest

from sim.cli.identification.excite import main as excite
from sim.cli.identification.identify import main as identify

pytestmark = pytest.mark.slow  # about 20 s: a design, a compiled loop and a fit


def test_excite_compare_identify(urdf_models, tmp_path):
    pytest.importorskip("sim.core.scenario_file")
    from sim.compare import main as compare

    ur5 = str(urdf_models / "ur5")
    assert excite(["--model", ur5, "--out", str(tmp_path / "exc"), "--periods", "3",
                   "--candidates", "5", "--iterations", "3", "--quiet"]) == 0
    assert compare(["--model", ur5, "--scenario", str(tmp_path / "exc" / "excitation.toml"),
                    "--controller", "computed_torque", "--dt", "1e-3", "--no-plots",
                    "--out", str(tmp_path / "run")]) == 0
    (run,) = (tmp_path / "run" / "trajectories").glob("*.npz")
    assert identify([str(run), "--model", ur5, "--out", str(tmp_path / "ur5_id"),
                     "--quiet"]) == 0
    record = json.loads((tmp_path / "ur5_id" / "identification.json").read_text())
    (fit,) = record["validation"]
    urdf, consistent = np.array(fit["URDF"]["rms"]), np.array(fit["consistent"]["rms"])
    assert (consistent <= 1.01 * urdf).all(), (consistent / urdf).round(4)
    assert min(record["consistency"]["consistent_min_pseudo_inertia_eigenvalue"]) > 0

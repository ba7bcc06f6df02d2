"""``<prefix>_reference``: the scenario's sines and steps in C, the engine's numbers exactly."""
from __future__ import annotations

import subprocess

import numpy as np
import pytest

from sim.core.scenarios import cases_for
from sim.export.c_source import c_array
from sim.export.harness import WARNINGS
from sim.export.write import write_export


@pytest.mark.parametrize("case", ["I", "II", "III"])
def test_reference_c_is_the_engines_reference(case, lab_spec, tmp_path):
    spec = lab_spec("computed_torque")
    scenario = cases_for(spec.model)[case]
    export = write_export(lab_spec("computed_torque", scenario=scenario), tmp_path)
    times = np.sort(np.random.default_rng(7).uniform(0.0, 20.0, 50))
    main = tmp_path / "ref.c"
    main.write_text(f"""
#include <stdio.h>
#include "computed_torque.h"
static const double times[50] = {c_array(times)};
int main(void) {{
    double q[2], dq[2], ddq[2];
    int k, i;
    for (k = 0; k < 50; ++k) {{
        computed_torque_reference(times[k], q, dq, ddq);
        for (i = 0; i < 2; ++i) printf("%.17g %.17g %.17g ", q[i], dq[i], ddq[i]);
        printf("\\n");
    }}
    return 0;
}}
""")
    exe = tmp_path / "ref"
    subprocess.run(["gcc", *WARNINGS, "-O3", "-ffp-contract=off", f"-I{tmp_path}", str(main),
                    str(tmp_path / "computed_torque.c"), "-o", str(exe), "-lm"], check=True)
    rows = np.loadtxt(subprocess.run([str(exe)], capture_output=True, text=True,
                                     check=True).stdout.splitlines()).reshape(50, 2, 3)
    # the engine's reference (the same CasADi expression) in its virtual machine: bit for bit
    fun = export.functions.reference
    for k, t in enumerate(times):
        q, dq, ddq = (np.asarray(v).ravel() for v in fun(t, export.functions.r))
        np.testing.assert_array_equal(rows[k].T, [q, dq, ddq])
    # and the scenario's own formulas (NumPy), to rounding
    q, dq, ddq = scenario.sample(times)
    for got, want in zip(np.moveaxis(rows, 2, 0), (q, dq, ddq)):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)

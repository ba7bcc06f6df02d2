"""``<prefix>_reference``: the scenario's sines and steps in C, the engine's numbers exactly."""
from __future__ import annotations

import subprocess
from pathlib import Path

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


def test_a_recordings_reference_is_its_samples_at_the_control_instants(lab_spec, tmp_path):
    """Tabulated at t_j = j P (the engine's samples, exactly), held between and after."""
    from sim.core.scenario_file import load_scenarios

    spec = lab_spec("lqrt")
    root = Path(__file__).resolve().parents[2]
    scenario = next(iter(load_scenarios(root / "scenarios" / "arm2_recorded.toml", spec.model,
                                        duration=spec.settings.duration).cases.values()))
    write_export(lab_spec("lqrt", scenario=scenario), tmp_path)
    # at the instants, a little after them, and past the horizon (0.3 s: 301 instants)
    instants = np.arange(0, 301) * 10 * 1e-4
    times = np.concatenate([instants, instants[:-1] + 4e-4, [0.5, 7.0]])
    main = tmp_path / "ref.c"
    main.write_text(f"""
#include <stdio.h>
#include "lqrt.h"
static const double times[{times.size}] = {c_array(times)};
int main(void) {{
    double q[2], dq[2], ddq[2];
    int k;
    for (k = 0; k < {times.size}; ++k) {{
        lqrt_reference(times[k], q, dq, ddq);
        printf("%.17g %.17g %.17g %.17g %.17g %.17g\\n", q[0], q[1], dq[0], dq[1], ddq[0], ddq[1]);
    }}
    return 0;
}}
""")
    exe = tmp_path / "ref"
    subprocess.run(["gcc", *WARNINGS, "-O2", f"-I{tmp_path}", str(main), str(tmp_path / "lqrt.c"),
                    "-o", str(exe), "-lm"], check=True)
    rows = np.loadtxt(subprocess.run([str(exe)], capture_output=True, text=True,
                                     check=True).stdout.splitlines())
    want = np.hstack(scenario.sample(np.arange(0, 301) * 10 * 1e-4))
    np.testing.assert_array_equal(rows[:301], want)          # exactly the samples
    np.testing.assert_array_equal(rows[301:601], want[:-1])  # held until the next instant
    np.testing.assert_array_equal(rows[601:], [want[-1], want[-1]])  # the last one after

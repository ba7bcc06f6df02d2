"""Cross-targets: the controller compiles for a Cortex-M7 (size, stack, state RAM reported)
and the harness built for aarch64 runs under qemu to the x86-64 numbers.

Skipped when the cross tools are absent locally; under CI (``CI=true``) their absence fails
(``.ci/run`` installs them: gcc-arm-none-eabi, libnewlib-arm-none-eabi,
gcc-aarch64-linux-gnu, libc6-dev-arm64-cross, qemu-user).
"""
from __future__ import annotations

import numpy as np
import pytest

from sim.export.check import compare, read_harness_csv
from sim.export.targets import (
    AARCH64_CC,
    CORTEX_M7,
    QEMU_AARCH64,
    aarch64_run,
    cortex_m7_build,
)
from tests.export.conftest import needs_tools


@pytest.mark.parametrize("single", [False, True], ids=["double", "float32"])
@pytest.mark.parametrize("law", ["ismc", "lqrt"])
def test_cortex_m7_build_reports_code_stack_and_state(law, single, exported):
    needs_tools(CORTEX_M7, "arm-none-eabi-size")
    export = exported(law, single)
    build = cortex_m7_build(export.files[0].parent, law, export.state_bytes)
    print(build.summary(law))
    assert build.data == 0  # no writable globals on the target either
    assert 0 < build.text < 64 * 1024
    assert set(build.stack) == {f"{law}_step", f"{law}_init"}  # every frame fixed in size
    assert all(0 <= size < 8 * 1024 for size in build.stack.values())  # a leaf may need none
    f = export.functions
    assert build.state == (4 if single else 8) * (max(1, f.n_xi) + 3 * f.n + f.delay_slots * f.n
                                                   + 1)


def test_aarch64_harness_under_qemu_matches_x86_64(exported, harness_run):
    needs_tools(AARCH64_CC, QEMU_AARCH64, "make")
    export = exported("oismc")
    x86_x, x86_tau = harness_run(export)
    csv = aarch64_run(export.files[0].parent, "oismc")
    arm_x, arm_tau = read_harness_csv(csv, export.functions.n)
    assert arm_x.shape == x86_x.shape
    result = compare(arm_x, arm_tau, x86_x, x86_tau[:-1])
    assert result.bitwise or max(result.max_rel.values()) <= 1e-12, result.summary()
    assert np.isfinite(arm_x).all()

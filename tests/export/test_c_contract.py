"""The exported C keeps its contract: strict C99, no allocation, no writable globals,
re-entrant, the state struct's size as reported, single precision when asked."""
from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest

from sim.export.c_body import LIBM
from sim.export.harness import WARNINGS

STRICT = ["gcc", *WARNINGS, "-O2"]


def _compile(folder, prefix, *extra):
    obj = folder / f"{prefix}.strict.o"
    done = subprocess.run([*STRICT, *extra, "-c", str(folder / f"{prefix}.c"), "-o", str(obj)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return obj


def _symbols(obj) -> list[tuple[str, str]]:
    out = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout
    return [(line.split()[-2], line.split()[-1]) for line in out.splitlines() if line.strip()]


@pytest.mark.parametrize("law", ["ismc", "computed_torque"])
@pytest.mark.parametrize("single", [False, True], ids=["double", "float32"])
def test_strict_c99_no_allocation_no_writable_globals(law, single, exported):
    export = exported(law, single)
    folder, prefix = export.files[0].parent, export.spec.prefix
    symbols = _symbols(_compile(folder, prefix))
    names = {name for _, name in symbols}
    assert not names & {"malloc", "calloc", "realloc", "free"}
    writable = [(kind, name) for kind, name in symbols if kind in "DdBbCGgSs"]
    assert not writable, f"writable globals: {writable}"
    public = sorted(name for kind, name in symbols if kind == "T")
    assert public == sorted(f"{prefix}_{f}" for f in ("init", "step", "reference"))
    # nothing but libm is called (gcc joins a sin and a cos of one angle into glibc's sincos)
    called = {name for kind, name in symbols if kind == "U"}
    libm = {*LIBM, *(f + "f" for f in LIBM), "sincos", "sincosf"}
    assert called <= libm, called - libm
    if single:  # the law's arithmetic in float: the f forms of libm (the reference stays double)
        assert called & {*(f + "f" for f in LIBM), "sincosf"}


def test_two_controllers_in_one_program_and_two_states_of_one(exported, tmp_path):
    """Several controllers link together (static internals, prefixed names), and two states
    of one controller do not share anything: stepping one leaves the other's result alone."""
    a, b = exported("ismc"), exported("lqrt")
    main = tmp_path / "main.c"
    main.write_text("""
#include <stdio.h>
#include "ismc.h"
#include "lqrt.h"
int main(void) {
    double q[2] = {0.1, -0.2}, dq[2] = {0, 0}, qr[2], dqr[2], ddqr[2], t1[2], t2[2], t3[2];
    ismc_state s1, s2; lqrt_state l;
    int k;
    ismc_reference(0.0, qr, dqr, ddqr);
    ismc_init(&s1, q, dq, qr, dqr, ddqr); ismc_init(&s2, q, dq, qr, dqr, ddqr);
    lqrt_init(&l, q, dq, qr, dqr, ddqr);
    for (k = 0; k < 5; ++k) {
        q[0] += 1e-3; ismc_step(&s1, q, dq, qr, dqr, ddqr, t1); lqrt_step(&l, q, dq, qr, dqr, ddqr, t3);
    }
    for (k = 0; k < 5; ++k) { q[0] -= 1e-3; }
    for (k = 0; k < 5; ++k) { q[0] += 1e-3; ismc_step(&s2, q, dq, qr, dqr, ddqr, t2); }
    printf("%d %d\\n", t1[0] == t2[0] && t1[1] == t2[1], (int)sizeof(ismc_state));
    return 0;
}
""")
    exe = tmp_path / "main"
    sources = [str(main), str(a.files[1]), str(b.files[1])]
    subprocess.run([*STRICT, f"-I{a.files[0].parent}", f"-I{b.files[0].parent}", *sources,
                    "-o", str(exe), "-lm"], check=True, capture_output=True, text=True)
    same, size = subprocess.run([str(exe)], capture_output=True, text=True,
                                check=True).stdout.split()
    assert same == "1"
    assert int(size) == a.state_bytes


@pytest.mark.parametrize("single", [False, True], ids=["double", "float32"])
def test_header_states_the_contract(single, exported):
    export = exported("oismc", single)
    header = export.source.header
    f = export.functions
    assert f"#define OISMC_N {f.n} " in header
    period = float(re.search(r"#define OISMC_PERIOD (\S+)", header).group(1))
    assert period == pytest.approx(1e-3, rel=1e-12)
    assert f"typedef {'float' if single else 'double'} oismc_real;" in header
    for name in ("oismc_init(", "oismc_step(", "oismc_reference(double t"):
        assert name in header
    np.testing.assert_array_equal(f.hw, export.functions.hw)  # the profile's numbers, once

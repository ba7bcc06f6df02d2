"""``harness.c`` and the ``Makefile`` of an export: the controller against the generated plant.

The harness runs the scenario's experiment as the engine does. For ``k = 0 .. steps``, with
``t_k = k dt``: at a control instant (``k`` a multiple of the period in steps) it calls
``<prefix>_step`` with the plant's ``q_k, dq_k`` and the reference at ``t_k``; it writes the
row ``t_k, q_k, dq_k, tau_k`` (``%.17g``: every double read back exactly); then one RK4 step
of the plant at ``dt`` with ``tau_k`` held (:func:`sim.engine.graph.build_plant_step`, the
model's ``f`` from ``generated/`` and the profile's friction, written as the engine writes
it) and the reference at ``t_k+1 = (k + 1) dt``. The last row, ``t = steps dt``, carries the
torque that would be held from there. The Makefile builds it with the engine's own
optimisation flags (:data:`sim.engine.backends.cache.COMPILE_FLAGS`, less those of a shared
library) and the strict warnings of the contract.
"""
from __future__ import annotations

from sim.engine.backends.cache import COMPILE_FLAGS
from sim.export.c_body import function_body
from sim.export.c_source import c_array, c_number

__all__ = ["harness_source", "makefile", "ENGINE_FLAGS", "WARNINGS"]

#: The engine's code-generation flags (what decides the numbers), without the shared library's.
ENGINE_FLAGS = tuple(f for f in COMPILE_FLAGS if f not in ("-shared", "-fPIC")
                     and not f.startswith("-Wl,"))
#: The warnings every exported file compiles clean with.
WARNINGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")

HARNESS = """\
/* harness.c: {prefix} against the plant {model}, RK4 at dt = {dt} s, the torque held between
 * control instants. Usage: ./harness [FILE.csv [STEPS]] (default: standard output, {steps}
 * steps). Writes t, q, dq, tau per step. */
#include <stdio.h>
#include <stdlib.h>
#include <math.h>

#include "{prefix}.h"

#define H_N {PREFIX}_N
#define H_DT {dt}
#define H_STEPS {steps}L
#define H_PERIOD_STEPS {period_steps}L

static const double h_p[{p_size}] = {p};
static const double h_hw[{hw_size}] = {hw};
static const double h_x0[2 * H_N] = {x0};

{plant_body}
int main(int argc, char **argv) {{
    double x[2 * H_N], x_next[2 * H_N], u[H_N], q_ref[H_N], dq_ref[H_N], ddq_ref[H_N];
    {prefix}_real q[H_N], dq[H_N], qr[H_N], dqr[H_N], ddqr[H_N], tau[H_N];
    {prefix}_state s;
    const double *arg[4];
    double *res[1];
    long k, steps = H_STEPS;
    int i;
    FILE *out = stdout;
    if (argc > 1 && !(out = fopen(argv[1], "w"))) {{
        perror(argv[1]);
        return 1;
    }}
    if (argc > 2) steps = strtol(argv[2], NULL, 10);
    for (i = 0; i < 2 * H_N; ++i) x[i] = h_x0[i];
    for (i = 0; i < H_N; ++i) u[i] = 0;
    {prefix}_reference(0.0, q_ref, dq_ref, ddq_ref);
    for (i = 0; i < H_N; ++i) {{
        q[i] = ({prefix}_real)x[i];
        dq[i] = ({prefix}_real)x[H_N + i];
        qr[i] = ({prefix}_real)q_ref[i];
        dqr[i] = ({prefix}_real)dq_ref[i];
        ddqr[i] = ({prefix}_real)ddq_ref[i];
    }}
    {prefix}_init(&s, q, dq, qr, dqr, ddqr);
    fprintf(out, "t");
    for (i = 0; i < H_N; ++i) fprintf(out, ",q%d", i + 1);
    for (i = 0; i < H_N; ++i) fprintf(out, ",dq%d", i + 1);
    for (i = 0; i < H_N; ++i) fprintf(out, ",tau%d", i + 1);
    fprintf(out, "\\n");
    for (k = 0; k <= steps; ++k) {{
        if (k % H_PERIOD_STEPS == 0) {{
            for (i = 0; i < H_N; ++i) {{
                q[i] = ({prefix}_real)x[i];
                dq[i] = ({prefix}_real)x[H_N + i];
                qr[i] = ({prefix}_real)q_ref[i];
                dqr[i] = ({prefix}_real)dq_ref[i];
                ddqr[i] = ({prefix}_real)ddq_ref[i];
            }}
            {prefix}_step(&s, q, dq, qr, dqr, ddqr, tau);
            for (i = 0; i < H_N; ++i) u[i] = (double)tau[i];
        }}
        fprintf(out, "%.17g", (double)k * H_DT);
        for (i = 0; i < 2 * H_N; ++i) fprintf(out, ",%.17g", x[i]);
        for (i = 0; i < H_N; ++i) fprintf(out, ",%.17g", u[i]);
        fprintf(out, "\\n");
        if (k == steps) break;
        arg[0] = x; arg[1] = u; arg[2] = h_p; arg[3] = h_hw;
        res[0] = x_next;
        h_plant(arg, res);
        for (i = 0; i < 2 * H_N; ++i) x[i] = x_next[i];
        {prefix}_reference(((double)k + 1.0) * H_DT, q_ref, dq_ref, ddq_ref);
    }}
    if (out != stdout && fclose(out) != 0) {{
        perror(argv[1]);
        return 1;
    }}
    return 0;
}}
"""

MAKEFILE = """\
# Build the exported controller {prefix} and its harness; `make run` writes harness.csv.
# The flags are the engine's ({engine}), so the harness reproduces its numbers;
# cross-compile with e.g. `make CC=aarch64-linux-gnu-gcc LDFLAGS=-static`.
CC = gcc
CFLAGS = {warnings} {engine}
LDFLAGS =
LDLIBS = -lm

all: harness

harness: harness.o {prefix}.o
\t$(CC) $(CFLAGS) $(LDFLAGS) -o $@ harness.o {prefix}.o $(LDLIBS)

harness.o: harness.c {prefix}.h
\t$(CC) $(CFLAGS) -c -o $@ harness.c

{prefix}.o: {prefix}.c {prefix}.h
\t$(CC) $(CFLAGS) -c -o $@ {prefix}.c

run: harness
\t./harness harness.csv

clean:
\trm -f harness harness.o {prefix}.o harness.csv

.PHONY: all run clean
"""


def harness_source(functions, prefix: str, model: str, steps: int) -> str:
    """``harness.c`` for ``functions`` (:class:`sim.export.functions.ExportFunctions`) under
    ``prefix``, running ``steps`` steps by default."""
    f = functions
    return HARNESS.format(prefix=prefix, PREFIX=prefix.upper(), model=model, dt=c_number(f.dt),
                          steps=steps, period_steps=f.period_steps, p_size=max(1, f.p.size),
                          p=c_array(f.p), hw_size=f.hw.size, hw=c_array(f.hw), x0=c_array(f.x0),
                          plant_body=function_body(f.plant, "h_plant", "double", False))


def makefile(prefix: str) -> str:
    """The ``Makefile`` of an export under ``prefix``."""
    return MAKEFILE.format(prefix=prefix, engine=" ".join(ENGINE_FLAGS),
                           warnings=" ".join(WARNINGS))

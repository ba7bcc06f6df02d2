"""``<prefix>.h`` and ``<prefix>.c``: the exported controller, its contract and its reference.

The header states the contract (:data:`HEADER`): ``<PREFIX>_N`` joints, the control period
``<PREFIX>_PERIOD``, the state struct ``<prefix>_state`` (the law's own states ``xi``, the
last encoder reading, the filtered rates, the delay line, the last command, whether a
period has run), ``<prefix>_init``, ``<prefix>_step`` and ``<prefix>_reference``. The source
holds the profile's constants (``hw``, the reference record ``r``, or a streamed scenario's
table of samples at the control instants) as ``static const`` arrays and the computations
as ``static`` functions written by :func:`sim.export.c_body.function_body` from the engine's
own sub-graphs, wrapped in
hand-written C that copies the state in and out. Nothing is allocated and nothing but the
caller's state struct changes: several controllers run in one program, each with its own
struct and prefix. Only ``<math.h>`` is included.
"""
from __future__ import annotations

import textwrap
from dataclasses import dataclass

import numpy as np

from sim.engine.graph import CONTROLLER_STEP_IN, CONTROLLER_STEP_OUT
from sim.export.c_body import function_body

__all__ = ["CSource", "c_source", "c_array", "c_number"]


def c_number(value: float, single: bool = False) -> str:
    """``value`` as a C literal that reads back to the same double (``repr``), or, with
    ``single``, to the nearest float (``f`` suffix); ``INFINITY`` and ``NAN`` by name."""
    value = float(value)
    if value != value:
        return "NAN"
    if value in (float("inf"), float("-inf")):
        return "INFINITY" if value > 0 else "-INFINITY"
    text = repr(value)
    if "." not in text and "e" not in text and "inf" not in text:
        text += ".0"
    return text + ("f" if single else "")


def c_array(values, single: bool = False, per_line: int = 4) -> str:
    """The initialiser ``{a, b, ...}`` of ``values`` (at least one entry: C has no empty
    arrays), wrapped every ``per_line`` numbers."""
    values = list(np.asarray(values, dtype=float).ravel()) or [0.0]
    rows = [", ".join(c_number(v, single) for v in values[i: i + per_line])
            for i in range(0, len(values), per_line)]
    return "{" + (",\n    ".join(rows) if len(rows) > 1 else rows[0]) + "}"


@dataclass(frozen=True)
class CSource:
    """The two files of an export: ``header`` (``<prefix>.h``) and ``source``
    (``<prefix>.c``)."""

    prefix: str
    header: str
    source: str


HEADER = """\
/* {prefix}.h: {title} on {model}, exported by armctl export (sampled-data controller).
 *
 * {summary}
 *
 * Contract. Call {prefix}_init once with the first measurement and reference, then
 * {prefix}_step once per control period {PREFIX}_PERIOD: it reads the measurement, runs the
 * encoder quantisation, the rate filter, the law, advances the law's own states by one
 * period and passes the command through the delay line of {delay} period(s) and the torque
 * limit; write the returned torque to the drives and hold it until the next call. This is
 * what armctl's engine simulated for this profile, bit for bit in double precision with
 * the engine's compiler flags. Vectors are in joint order, base to tip: angles in rad, rates
 * in rad/s, accelerations in rad/s^2, torques in N m (m, m/s, m/s^2 and N on a prismatic
 * joint). Nothing here allocates or keeps global state: one {prefix}_state per controller.
 */
#ifndef {PREFIX}_H
#define {PREFIX}_H

#define {PREFIX}_N {n}            /* joints */
#define {PREFIX}_PERIOD {period}   /* control period, s */
#define {PREFIX}_N_XI {n_xi}         /* the law's own states */
#define {PREFIX}_DELAY {delay}        /* control periods from a measurement to its torque */

typedef {real} {prefix}_real;

typedef struct {{
    {prefix}_real xi[{xi_rows}];            /* the law's own states{xi_note} */
    {prefix}_real q_prev[{n}];        /* the last encoder reading, rad */
    {prefix}_real v_filt[{n}];        /* the filtered rates, rad/s */
    {prefix}_real delay_line[{line}];   /* the commands not yet applied, newest first, N m */
    {prefix}_real u_cmd[{n}];         /* the law's last command (before delay and limit), N m */
    int started;               /* 0 until the first period has run */
}} {prefix}_state;

/* The state before the first period, from the measured start (q0 as the encoder gives it or
 * unquantised, dq0 the rates: at rest, zeros) and the reference at t = 0. */
void {prefix}_init({prefix}_state *s, const {prefix}_real q0[], const {prefix}_real dq0[],
{pad_init}const {prefix}_real q_ref0[], const {prefix}_real dq_ref0[],
{pad_init}const {prefix}_real ddq_ref0[]);

/* One control period: read the measurement, return the torque to apply until the next call.
{step_doc} */
void {prefix}_step({prefix}_state *s, const {prefix}_real q_meas[], const {prefix}_real dq_meas[],
{pad_step}const {prefix}_real q_ref[], const {prefix}_real dq_ref[],
{pad_step}const {prefix}_real ddq_ref[], {prefix}_real tau[]);

/* The reference of the scenario exported with it{scenario}: q, dq, ddq at t (s).{table_note} */
void {prefix}_reference(double t, double q[], double dq[], double ddq[]);

#endif
"""

SOURCE = """\
/* {prefix}.c: {title} on {model}, exported by armctl export; see {prefix}.h. */
#include <math.h>

#include "{prefix}.h"

#define {PREFIX}_HW_SIZE {hw_size}
#define {PREFIX}_RATE_ALPHA {alpha_index}   /* entry of hw: the rate filter's pole, < 0: none */

/* The profile's runtime vector (torque limit, friction, period in steps, delay, encoder
 * step, rate-filter pole, speed limit, armature), as the engine's hw input. */
static const {prefix}_real {prefix}_hw[{PREFIX}_HW_SIZE] = {hw};
{reference_data}
{step_body}
{init_body}
void {prefix}_init({prefix}_state *s, const {prefix}_real q0[], const {prefix}_real dq0[],
{pad_init}const {prefix}_real q_ref0[], const {prefix}_real dq_ref0[],
{pad_init}const {prefix}_real ddq_ref0[]) {{
    {prefix}_real ref0[3 * {PREFIX}_N];
    const {prefix}_real *arg[4];
    {prefix}_real *res[3];
    int i;
    for (i = 0; i < {PREFIX}_N; ++i) {{
        ref0[i] = q_ref0[i];
        ref0[{PREFIX}_N + i] = dq_ref0[i];
        ref0[2 * {PREFIX}_N + i] = ddq_ref0[i];
    }}
    arg[0] = q0; arg[1] = dq0; arg[2] = ref0; arg[3] = {prefix}_hw;
    res[0] = s->xi; res[1] = s->q_prev; res[2] = s->v_filt;
    for (i = 0; i < {xi_rows}; ++i) s->xi[i] = 0;
    {prefix}_eval_init(arg, res);
    for (i = 0; i < {line}; ++i) s->delay_line[i] = 0;
    for (i = 0; i < {PREFIX}_N; ++i) s->u_cmd[i] = 0;
    s->started = 0;
}}

void {prefix}_step({prefix}_state *s, const {prefix}_real q_meas[], const {prefix}_real dq_meas[],
{pad_step}const {prefix}_real q_ref[], const {prefix}_real dq_ref[],
{pad_step}const {prefix}_real ddq_ref[], {prefix}_real tau[]) {{
    {prefix}_real hw[{PREFIX}_HW_SIZE], ref[3 * {PREFIX}_N], rates[{PREFIX}_N], k;
    {prefix}_real applied[{PREFIX}_N], xi[{xi_rows}], q_prev[{PREFIX}_N], v_filt[{PREFIX}_N];
    {prefix}_real line[{line}], u_cmd[{PREFIX}_N];
    const {prefix}_real *arg[{n_in}];
    {prefix}_real *res[{n_out}];
    int i;
    for (i = 0; i < {PREFIX}_HW_SIZE; ++i) hw[i] = {prefix}_hw[i];
    for (i = 0; i < {PREFIX}_N; ++i) {{
        ref[i] = q_ref[i];
        ref[{PREFIX}_N + i] = dq_ref[i];
        ref[2 * {PREFIX}_N + i] = ddq_ref[i];
        rates[i] = dq_meas ? dq_meas[i] : 0;
    }}
    /* without measured rates and without a rate filter: the plain difference per period */
    if (!dq_meas && hw[{PREFIX}_RATE_ALPHA] < 0) hw[{PREFIX}_RATE_ALPHA] = 0;
    k = s->started ? 1 : 0;
{arg_lines}
{res_lines}
    {prefix}_eval_step(arg, res);
    for (i = 0; i < {PREFIX}_N_XI; ++i) s->xi[i] = xi[i];
    for (i = 0; i < {line}; ++i) s->delay_line[i] = line[i];
    for (i = 0; i < {PREFIX}_N; ++i) {{
        s->q_prev[i] = q_prev[i];
        s->v_filt[i] = v_filt[i];
        s->u_cmd[i] = u_cmd[i];
        tau[i] = applied[i];
    }}
    s->started = 1;
}}

{reference_definition}"""

#: ``<prefix>_reference`` of sines and steps: the engine's expression of ``t`` and ``r``.
SINES = """\
{reference_body}
void {prefix}_reference(double t, double q[], double dq[], double ddq[]) {{
    const double *arg[2];
    double *res[3];
    arg[0] = &t; arg[1] = {prefix}_r;
    res[0] = q; res[1] = dq; res[2] = ddq;
    {prefix}_eval_reference(arg, res);
}}
"""

#: ``<prefix>_reference`` of a streamed scenario: its samples at the control instants.
TABLE = """\
#define {PREFIX}_REF_ROWS {rows}
/* q_r, dq_r, ddq_r at t_j = j {PREFIX}_PERIOD, j = 0 .. {PREFIX}_REF_ROWS - 1 */
static const double {prefix}_ref_table[{PREFIX}_REF_ROWS * 3 * {PREFIX}_N] = {table};

void {prefix}_reference(double t, double q[], double dq[], double ddq[]) {{
    double j = floor(t / {PREFIX}_PERIOD + 0.5);
    long row = 0;
    int i;
    if (j >= {PREFIX}_REF_ROWS - 1) row = {PREFIX}_REF_ROWS - 1;
    else if (j > 0) row = (long)j;
    for (i = 0; i < {PREFIX}_N; ++i) {{
        q[i] = {prefix}_ref_table[3 * {PREFIX}_N * row + i];
        dq[i] = {prefix}_ref_table[3 * {PREFIX}_N * row + {PREFIX}_N + i];
        ddq[i] = {prefix}_ref_table[3 * {PREFIX}_N * row + 2 * {PREFIX}_N + i];
    }}
}}
"""

#: What ``<prefix>_step`` passes for each input and output of the engine's controller step.
_STEP_ARGS = {"q": "q_meas", "dq": "rates", "xi": "s->xi", "q_prev": "s->q_prev",
              "v_filt": "s->v_filt", "delay_line": "s->delay_line", "ref": "ref", "hw": "hw",
              "k": "&k"}
_STEP_RESULTS = {"tau": "applied", "xi_next": "xi", "q_prev_next": "q_prev",
                 "v_filt_next": "v_filt", "delay_line_next": "line", "u_cmd": "u_cmd"}


def c_source(functions, prefix: str, *, title: str, model: str, summary: str,
             scenario: str, single: bool = False) -> CSource:
    """The :class:`CSource` of ``functions`` (:class:`sim.export.functions.ExportFunctions`)
    under ``prefix`` (a C identifier), in double or, with ``single``, float; ``title``,
    ``model``, ``summary`` and ``scenario`` describe it in the header."""
    f = functions
    real = "float" if single else "double"
    profile = f.hw
    encoder = f.hw[f.hw_index("resolution"): f.hw_index("resolution") + f.n]
    alpha = f.hw[f.hw_index("rate_alpha")]
    words = {
        "prefix": prefix, "PREFIX": prefix.upper(), "title": title, "model": model,
        "summary": summary, "n": f.n, "period": c_number(f.period), "n_xi": f.n_xi,
        "delay": int(round(profile[f.hw_index("delay")])), "real": real,
        "xi_rows": max(1, f.n_xi), "xi_note": "" if f.n_xi else " (none: one unused entry)",
        "line": f.delay_slots * f.n,
        "encoder": (" (none: read as given)" if not encoder.any() else
                    f" (step {encoder[0]:.6g} rad on every joint)" if (encoder == encoder[0]).all()
                    else " (steps " + ", ".join(f"{h:.6g}" for h in encoder) + " rad; 0: read "
                    "as given)"),
        "rates": ("Ignored by the law: its rates come from the encoder angles through the "
                  "rate filter; a torque-speed limit reads them (NULL: the joints as at rest)."
                  if alpha >= 0 else
                  "The law uses them as given (NULL: the plain difference of the encoder "
                  "angles over the period instead)."),
        "scenario": f" ({scenario})" if scenario else "",
        "table_note": ("" if f.table is None else
                       f"\n * Tabulated at the {f.table.shape[0]} control instants of the "
                       f"exported horizon (the\n * engine's samples), held between them "
                       "and after the last."),
        "pad_init": " " * (len(f"void {prefix}_init(")),
        "pad_step": " " * (len(f"void {prefix}_step(")),
    }
    words["summary"] = "\n * ".join(textwrap.wrap(summary, 88))
    step_doc = [f"q_meas: the joint angles, quantised here to the profile's encoder"
                f"{words['encoder']}.", f"dq_meas: the joint rates, or NULL. {words['rates']}",
                "q_ref, dq_ref, ddq_ref: the reference at this instant.",
                f"tau: out, the torque to hold until the next call, N m ({f.n} entries)."]
    words["step_doc"] = "\n".join(" * " + line for text in step_doc
                                  for line in textwrap.wrap(text, 88))
    header = HEADER.format(**words)
    step_args = "\n".join(f"    arg[{i}] = {_STEP_ARGS[name]};"
                          for i, name in enumerate(CONTROLLER_STEP_IN))
    step_res = "\n".join(f"    res[{i}] = {_STEP_RESULTS[name]};"
                         for i, name in enumerate(CONTROLLER_STEP_OUT))
    if f.table is None:
        reference = SINES.format(
            prefix=prefix, reference_body=function_body(f.reference, f"{prefix}_eval_reference",
                                                        "double", False))
        data = ("/* The reference: offset, amplitude, omega, phase per joint "
                "(q_r = c + a sin(w t + phi)). */\n"
                f"static const double {prefix}_r[{f.r.size}] = {c_array(f.r)};\n")
    else:
        reference = TABLE.format(prefix=prefix, PREFIX=prefix.upper(), rows=f.table.shape[0],
                                 table=c_array(f.table, per_line=3 * f.n))
        data = ""
    source = SOURCE.format(
        **words, hw_size=f.hw.size, alpha_index=f.hw_index("rate_alpha"),
        hw=c_array(f.hw, single), reference_data=data, reference_definition=reference,
        step_body=function_body(f.step, f"{prefix}_eval_step", f"{prefix}_real", single),
        init_body=function_body(f.init, f"{prefix}_eval_init", f"{prefix}_real", single),
        arg_lines=step_args, res_lines=step_res, n_in=len(CONTROLLER_STEP_IN),
        n_out=len(CONTROLLER_STEP_OUT))
    return CSource(prefix=prefix, header=header, source=source)

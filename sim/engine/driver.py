"""C source of the compiled horizon: CasADi's generated step and init, driven by one loop.

``sim.engine.graph.build_run`` states the horizon as nested ``mapaccum`` blocks. Generated
to C, that form copies every block's outputs from its work vector into the caller's
arrays, once per nesting level. Measured by ``python -m bench``, that cost 1.35x on
top of the step itself and a work vector twice the trajectory's size. This module
writes the same horizon as a plain loop around the CasADi-generated ``step``, which
reads ``z_k`` from and writes ``z_{k+1}`` and ``u_k`` into the caller's output arrays
in place. The loop exports CasADi's external-function interface, so
``casadi.external`` loads it like any generated function. Inputs, outputs, names and
shapes are those of ``build_run``, taken from one :class:`~sim.engine.layout.RunLayout`;
the step's and init's arguments are wired by name. The tests hold the two forms
against each other to 1e-12.
"""
from __future__ import annotations

from pathlib import Path

import casadi as ca

from sim.engine.layout import RUN_OUTPUTS, RunLayout

__all__ = ["write_horizon_source"]

_TEMPLATE = r"""
/* armctl horizon driver: z(k+1), u(k) = STEP(z(k), ...), k = 0..N-1,
   z(0) = [0, x0, INIT(...)]. Written by sim/engine/driver.py. */
#define H_N {steps}LL
#define H_NZ {nz}
#define H_NX {nx}
#define H_NU {nu}
#define H_N_IN {n_in}
#define H_N_OUT {n_out}
{sparsities}

static casadi_int h_max(casadi_int a, casadi_int b) {{ return a > b ? a : b; }}

static void h_sizes(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {{
  casadi_int a1, r1, i1, w1, a2, r2, i2, w2;
  {step}_work(&a1, &r1, &i1, &w1);
  {init}_work(&a2, &r2, &i2, &w2);
  *sz_arg = h_max(a1, a2);
  *sz_res = h_max(r1, r2);
  *sz_iw = h_max(i1, i2);
  *sz_w = h_max(w1, w2);
}}

CASADI_SYMBOL_EXPORT int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw,
                                casadi_real* w, int mem) {{
  casadi_int sa, sr, si, sw, k, i;
  const casadi_real** sarg;
  casadi_real** sres;
  casadi_real *work, *scratch, *z0, *zk_next, *uk;
  const casadi_real* zk;
  h_sizes(&sa, &sr, &si, &sw);
  sarg = arg + H_N_IN;        /* the step's own argument pointers follow ours */
  sres = res + H_N_OUT;
  work = w;
  scratch = w + sw;           /* 3 nz + nu doubles for outputs the caller did not ask for */
  z0 = res[{out_z0}] ? res[{out_z0}] : scratch;
  /* z_0 = [0, x0, xi_0] */
  z0[0] = 0;
  for (i = 0; i < H_NX; ++i) z0[1 + i] = arg[{in_x0}] ? arg[{in_x0}][i] : 0;
{init_args}
  sres[0] = z0 + 1 + H_NX;
  if ({init}(sarg, sres, iw, work, 0)) return 1;
  zk = z0;
  for (k = 0; k < H_N; ++k) {{
    zk_next = res[{out_z}] ? res[{out_z}] + k * H_NZ : scratch + H_NZ * (1 + (k & 1));
    uk = res[{out_u}] ? res[{out_u}] + k * H_NU : scratch + 3 * H_NZ;
{step_args}
    sres[0] = zk_next; sres[1] = uk;
    if ({step}(sarg, sres, iw, work, 0)) return 1;
    zk = zk_next;
  }}
  return 0;
}}

CASADI_SYMBOL_EXPORT int {name}_alloc_mem(void) {{ return 0; }}
CASADI_SYMBOL_EXPORT int {name}_init_mem(int mem) {{ return 0; }}
CASADI_SYMBOL_EXPORT void {name}_free_mem(int mem) {{ }}
CASADI_SYMBOL_EXPORT int {name}_checkout(void) {{ return 0; }}
CASADI_SYMBOL_EXPORT void {name}_release(int mem) {{ }}
CASADI_SYMBOL_EXPORT void {name}_incref(void) {{ }}
CASADI_SYMBOL_EXPORT void {name}_decref(void) {{ }}
CASADI_SYMBOL_EXPORT casadi_int {name}_n_in(void) {{ return H_N_IN; }}
CASADI_SYMBOL_EXPORT casadi_int {name}_n_out(void) {{ return H_N_OUT; }}
CASADI_SYMBOL_EXPORT casadi_real {name}_default_in(casadi_int i) {{ return 0; }}

CASADI_SYMBOL_EXPORT const char* {name}_name_in(casadi_int i) {{
  switch (i) {{
{name_in}
    default: return 0;
  }}
}}

CASADI_SYMBOL_EXPORT const char* {name}_name_out(casadi_int i) {{
  switch (i) {{
{name_out}
    default: return 0;
  }}
}}

CASADI_SYMBOL_EXPORT const casadi_int* {name}_sparsity_in(casadi_int i) {{
  switch (i) {{
{sparsity_in}
    default: return 0;
  }}
}}

CASADI_SYMBOL_EXPORT const casadi_int* {name}_sparsity_out(casadi_int i) {{
  switch (i) {{
{sparsity_out}
    default: return 0;
  }}
}}

CASADI_SYMBOL_EXPORT int {name}_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                                     casadi_int* sz_w) {{
  casadi_int sa, sr, si, sw;
  h_sizes(&sa, &sr, &si, &sw);
  if (sz_arg) *sz_arg = H_N_IN + sa;
  if (sz_res) *sz_res = H_N_OUT + sr;
  if (sz_iw) *sz_iw = si;
  if (sz_w) *sz_w = sw + 3 * H_NZ + H_NU;
  return 0;
}}

CASADI_SYMBOL_EXPORT int {name}_work_bytes(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                                           casadi_int* sz_w) {{
  {name}_work(sz_arg, sz_res, sz_iw, sz_w);
  if (sz_arg) *sz_arg *= sizeof(const casadi_real*);
  if (sz_res) *sz_res *= sizeof(casadi_real*);
  if (sz_iw) *sz_iw *= sizeof(casadi_int);
  if (sz_w) *sz_w *= sizeof(casadi_real);
  return 0;
}}
"""


def _renamed(fun: ca.Function, name: str) -> ca.Function:
    """``fun`` under another C name, with every output dense (all entries written)."""
    args = fun.sx_in()
    outs = [ca.densify(o) for o in fun.call(args)]
    return ca.Function(name, args, outs, fun.name_in(), fun.name_out())


def _switch(entries: list[str]) -> str:
    return "\n".join(f"    case {i}: return {entry};" for i, entry in enumerate(entries))


def _wiring(fun: ca.Function, layout: RunLayout, carried: str | None, indent: str) -> str:
    """``sarg[i] = ...;`` for every input of ``fun``, found in the run's inputs by name.

    The input called ``carried`` is the sample ``zk``; per-step inputs point at
    column ``k`` of the run's input.
    """
    lines = []
    for i, name in enumerate(fun.name_in()):
        if name == carried:
            lines.append(f"sarg[{i}] = zk;")
            continue
        j = layout.names.index(name)
        if layout.port(name).per_step:
            rows = layout.port(name).rows
            lines.append(f"sarg[{i}] = arg[{j}] ? arg[{j}] + k * {rows} : 0;")
        else:
            lines.append(f"sarg[{i}] = arg[{j}];")
    return "\n".join(indent + line for line in lines)


def write_horizon_source(path: Path, name: str, step: ca.Function, init: ca.Function,
                         steps: int, layout: RunLayout) -> None:
    """Write the C source of ``name(<layout's inputs>) -> (z0, z, u)`` to ``path``.

    ``step`` and ``init`` are :func:`sim.engine.graph.build_step` and ``build_init``
    for ``layout``. The file holds CasADi's code for both, under the names
    ``<name>_step`` and ``<name>_init``, followed by the loop of ``_TEMPLATE``.
    """
    path = Path(path)
    step_c, init_c = _renamed(step, f"{name}_step"), _renamed(init, f"{name}_init")
    gen = ca.CodeGenerator(path.name, {"with_header": False})
    gen.add(step_c)
    gen.add(init_c)
    gen.generate(str(path.parent) + "/")
    nz, n = layout.sample.size, layout.n
    shapes_in = [(p.rows, steps if p.per_step else 1) for p in layout.inputs]
    shapes_out = {"z0": (nz, 1), "z": (nz, steps), "u": (n, steps)}
    # dense column-major sparsity: {rows, cols, 1} is CasADi's compressed "dense" marker
    sparsities = [f"static const casadi_int h_sp_in_{p.name}[3] = {{{r}, {c}, 1}};"
                  for p, (r, c) in zip(layout.inputs, shapes_in)]
    sparsities += [f"static const casadi_int h_sp_out_{k}[3] = {{{r}, {c}, 1}};"
                   for k, (r, c) in shapes_out.items()]
    driver = _TEMPLATE.format(
        name=name, step=step_c.name(), init=init_c.name(), steps=steps, nz=nz, nx=2 * n, nu=n,
        n_in=len(layout.inputs), n_out=len(RUN_OUTPUTS), sparsities="\n".join(sparsities),
        in_x0=layout.names.index("x0"), out_z0=RUN_OUTPUTS.index("z0"),
        out_z=RUN_OUTPUTS.index("z"), out_u=RUN_OUTPUTS.index("u"),
        init_args=_wiring(init, layout, None, "  "), step_args=_wiring(step, layout, "z", "    "),
        name_in=_switch([f'"{p.name}"' for p in layout.inputs]),
        name_out=_switch([f'"{k}"' for k in RUN_OUTPUTS]),
        sparsity_in=_switch([f"h_sp_in_{p.name}" for p in layout.inputs]),
        sparsity_out=_switch([f"h_sp_out_{k}" for k in RUN_OUTPUTS]))
    source = path.read_text()
    marker = "#ifdef __cplusplus\n} /* extern \"C\" */\n#endif"
    if marker not in source:
        raise RuntimeError("unexpected layout of CasADi's generated C: no extern \"C\" trailer")
    head, tail = source.rsplit(marker, 1)
    path.write_text(head + driver + "\n" + marker + tail)

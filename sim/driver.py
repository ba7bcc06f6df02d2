"""C source of the compiled horizon: CasADi's generated step and init, driven by one loop.

``sim.engine.build_run`` states the horizon as nested ``mapaccum`` blocks. Generated to
C, that form copies every block's outputs from its work vector into the caller's
arrays, once per nesting level. Measured by ``python -m bench``, that cost 1.35x on
top of the step itself and a work vector twice the trajectory's size. This module
writes the same horizon as a plain loop around the CasADi-generated ``step``, which
reads ``z_k`` from and writes ``z_{k+1}`` and ``u_k`` into the caller's output arrays
in place. The loop exports CasADi's external-function interface, so
``casadi.external`` loads it like any generated function. Inputs, outputs, names and
shapes are those of ``build_run``; the tests hold the two against each other to 1e-12.
"""
from __future__ import annotations

from pathlib import Path

import casadi as ca

__all__ = ["write_horizon_source"]

_TEMPLATE = r"""
/* armctl horizon driver: z(k+1), u(k) = STEP(z(k), p, r, d, theta[, w(k)]), k = 0..N-1,
   z(0) = [0, x0, INIT(x0, r, theta)]. Written by sim/driver.py. */
#define H_N {steps}LL
#define H_NZ {nz}
#define H_NX {nx}
#define H_NU {nu}
#define H_NW {nw}
#define H_N_IN {n_in}
static const casadi_int h_sp_x0[3] = {{{nx}, 1, 1}};
static const casadi_int h_sp_p[3] = {{{np_}, 1, 1}};
static const casadi_int h_sp_r[3] = {{{nr}, 1, 1}};
static const casadi_int h_sp_d[3] = {{{nd}, 1, 1}};
static const casadi_int h_sp_theta[3] = {{{ntheta}, 1, 1}};
static const casadi_int h_sp_w[3] = {{{nw}, {steps}, 1}};
static const casadi_int h_sp_z0[3] = {{{nz}, 1, 1}};
static const casadi_int h_sp_z[3] = {{{nz}, {steps}, 1}};
static const casadi_int h_sp_u[3] = {{{nu}, {steps}, 1}};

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
  sres = res + 3;
  work = w;
  scratch = w + sw;           /* 3 nz + nu doubles for outputs the caller did not ask for */
  z0 = res[0] ? res[0] : scratch;
  /* z_0 = [0, x0, xi_0] */
  z0[0] = 0;
  for (i = 0; i < H_NX; ++i) z0[1 + i] = arg[0] ? arg[0][i] : 0;
  sarg[0] = arg[0]; sarg[1] = arg[2]; sarg[2] = arg[4];
  sres[0] = z0 + 1 + H_NX;
  if ({init}(sarg, sres, iw, work, 0)) return 1;
  zk = z0;
  for (k = 0; k < H_N; ++k) {{
    zk_next = res[1] ? res[1] + k * H_NZ : scratch + H_NZ * (1 + (k & 1));
    uk = res[2] ? res[2] + k * H_NU : scratch + 3 * H_NZ;
    sarg[0] = zk; sarg[1] = arg[1]; sarg[2] = arg[2]; sarg[3] = arg[3]; sarg[4] = arg[4];
#if H_NW > 0
    sarg[5] = arg[5] ? arg[5] + k * H_NW : 0;
#endif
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
CASADI_SYMBOL_EXPORT casadi_int {name}_n_out(void) {{ return 3; }}
CASADI_SYMBOL_EXPORT casadi_real {name}_default_in(casadi_int i) {{ return 0; }}

CASADI_SYMBOL_EXPORT const char* {name}_name_in(casadi_int i) {{
  switch (i) {{
    case 0: return "x0"; case 1: return "p"; case 2: return "r"; case 3: return "d";
    case 4: return "theta"; case 5: return H_NW > 0 ? "w" : 0;
    default: return 0;
  }}
}}

CASADI_SYMBOL_EXPORT const char* {name}_name_out(casadi_int i) {{
  switch (i) {{ case 0: return "z0"; case 1: return "z"; case 2: return "u"; default: return 0; }}
}}

CASADI_SYMBOL_EXPORT const casadi_int* {name}_sparsity_in(casadi_int i) {{
  switch (i) {{
    case 0: return h_sp_x0; case 1: return h_sp_p; case 2: return h_sp_r; case 3: return h_sp_d;
    case 4: return h_sp_theta; case 5: return H_NW > 0 ? h_sp_w : 0;
    default: return 0;
  }}
}}

CASADI_SYMBOL_EXPORT const casadi_int* {name}_sparsity_out(casadi_int i) {{
  switch (i) {{ case 0: return h_sp_z0; case 1: return h_sp_z; case 2: return h_sp_u; default: return 0; }}
}}

CASADI_SYMBOL_EXPORT int {name}_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                                     casadi_int* sz_w) {{
  casadi_int sa, sr, si, sw;
  h_sizes(&sa, &sr, &si, &sw);
  if (sz_arg) *sz_arg = H_N_IN + sa;
  if (sz_res) *sz_res = 3 + sr;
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


def write_horizon_source(path: Path, name: str, step: ca.Function, init: ca.Function,
                         steps: int, n: int) -> None:
    """Write the C source of ``name(x0, p, r, d, theta[, w]) -> (z0, z, u)`` to ``path``.

    ``step`` and ``init`` are :func:`sim.engine.build_step` and ``build_init``; ``n``
    is the number of joints. The file holds CasADi's code for both, under the names
    ``<name>_step`` and ``<name>_init``, followed by the loop of ``_TEMPLATE``.
    """
    path = Path(path)
    step_c, init_c = _renamed(step, f"{name}_step"), _renamed(init, f"{name}_init")
    gen = ca.CodeGenerator(path.name, {"with_header": False})
    gen.add(step_c)
    gen.add(init_c)
    gen.generate(str(path.parent) + "/")
    nz = step.sparsity_in(0).shape[0]
    nw = step.sparsity_in(5).shape[0] if step.n_in() > 5 else 0
    driver = _TEMPLATE.format(
        name=name, step=step_c.name(), init=init_c.name(), steps=steps, nz=nz, nx=2 * n, nu=n,
        nw=nw, n_in=step.n_in(), np_=step.sparsity_in(1).shape[0], nr=step.sparsity_in(2).shape[0],
        nd=step.sparsity_in(3).shape[0],
        ntheta=step.sparsity_in(4).shape[0])
    source = path.read_text()
    marker = "#ifdef __cplusplus\n} /* extern \"C\" */\n#endif"
    if marker not in source:
        raise RuntimeError("unexpected layout of CasADi's generated C: no extern \"C\" trailer")
    head, tail = source.rsplit(marker, 1)
    path.write_text(head + driver + "\n" + marker + tail)

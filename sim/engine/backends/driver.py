"""C source of the compiled horizon: the closed-loop step (:mod:`sim.engine.backends.codegen`) in a loop.

The scalar driver advances the carried state ``z`` (:func:`~sim.engine.layout.sample_layout`)
of one run by ``steps`` steps from ``z0``, optionally writes every ``save_every``-th sample and
torque into the caller's arrays, stops after the step at which the run diverges (the
accumulator ``bad`` turns 1) and leaves the last ``z`` in ``z_end``::

    long long <name>_drive(const double *z0, double *z_end, const double *const *constants,
                           const double *w, long long steps, long long save_every,
                           double *rec_z, double *rec_u, double *rec_u_cmd);

``constants`` points at the step's constant inputs in :attr:`RunLayout.constants` order; ``w``
at ``steps`` rows of the per-step input (or NULL); ``rec_z`` receives the recorded blocks
(:data:`~sim.engine.layout.RECORDED`) of each sample ``z_{k+1}`` with ``k + 1`` a multiple of
``save_every`` (counted from the global step ``z[0]``), ``rec_u``/``rec_u_cmd`` the torques
``u_k`` with ``k`` a multiple; any of them may be NULL. It returns the number of steps taken
(fewer than ``steps`` only for a run that diverged).

The lane driver runs W runs in lockstep, one per SIMD lane, and keeps no trajectory::

    long long <name>_drive_lanes(const double *z0, double *z_end,
                                 const double *const *constants, const double *const *w,
                                 long long steps);

with every array in lane-interleaved layout (entry ``j`` of run ``l`` at ``[j * W + l]``) and
``w`` one pointer per run (rows of its per-step input, or NULL). A lane that diverges keeps
its divergence record and does not disturb the others; the loop ends when all have diverged.
Inputs are wired to the step's arguments by name, through one
:class:`~sim.engine.layout.RunLayout`. Both drivers are called through ``ctypes``, which
releases the GIL.
"""
from __future__ import annotations

from pathlib import Path

import casadi as ca

from sim.engine.backends.codegen import (
    hoisted_source,
    passthrough_entries,
    vector_preamble,
)
from sim.engine.layout import RECORDED, RunLayout, accumulator_layout

__all__ = ["write_driver_source", "write_lanes_source", "recorded_size", "DRIVE_SUFFIX",
           "LANES_SUFFIX"]

DRIVE_SUFFIX = "_drive"
LANES_SUFFIX = "_drive_lanes"

_HEADER = "/* armctl closed-loop driver, written by sim/engine/backends/driver.py */\n" \
          "#include <math.h>\n#include <stddef.h>\n"

_SCALAR = r"""
long long {name}_drive(const double* z0, double* z_end, const double* const* constants,
                       const double* w, long long steps, long long save_every,
                       double* rec_z, double* rec_u, double* rec_u_cmd) {{
  double za[{nz}], zb[{nz}], u[{nu}], u_cmd[{nu}];
  double *zk = za, *zn = zb, *swap;
  const double* arg[{n_in}];
  double* res[3];
  long long k, g, i, saved_z = 0, saved_u = 0;
  double c[{nc}];
  for (i = 0; i < {nz}; ++i) za[i] = z0[i];
{wiring}
{no_step_input}
  arg[{z_arg}] = za;
  {name}_step_invariant(arg, c);
  res[1] = u; res[2] = u_cmd;
  for (k = 0; k < steps; ++k) {{
    g = (long long) zk[0];
    arg[{z_arg}] = zk; res[0] = zn;
{per_step}
    {name}_step(arg, c, res);
    if (g % save_every == 0) {{
      if (rec_u) for (i = 0; i < {nu}; ++i) rec_u[saved_u * {nu} + i] = u[i];
      if (rec_u_cmd) for (i = 0; i < {nu}; ++i) rec_u_cmd[saved_u * {nu} + i] = u_cmd[i];
      ++saved_u;
    }}
    if ((g + 1) % save_every == 0) {{
      if (rec_z) {{
{record}
      }}
      ++saved_z;
    }}
    swap = zk; zk = zn; zn = swap;
    if (zk[{bad}] != 0) {{ ++k; break; }}
  }}
  for (i = 0; i < {nz}; ++i) z_end[i] = zk[i];
  return k;
}}
"""

_LANES = r"""
long long {name}_drive_lanes(const double* z0, double* z_end, const double* const* constants,
                             const double* const* w, long long steps) {{
  static const int W = V_W;
  double za[{nz} * V_W] __attribute__((aligned(64))), zb[{nz} * V_W] __attribute__((aligned(64)));
  double u[{nu} * V_W] __attribute__((aligned(64))), u_cmd[{nu} * V_W] __attribute__((aligned(64)));
  double wk[{nw_or_1} * V_W] __attribute__((aligned(64)));
  vd c[{nc}];
  double *zk = za, *zn = zb, *swap;
  const double* arg[{n_in}];
  double* res[3];
  long long k, i, l, live;
  for (i = 0; i < {nz} * W; ++i) za[i] = z0[i];
{wiring}
{no_step_input}
  arg[{z_arg}] = za;
  {name}_step_invariant(arg, c);
  res[1] = u; res[2] = u_cmd;
  for (k = 0; k < steps; ++k) {{
    arg[{z_arg}] = zk; res[0] = zn;
{per_step}
    {name}_step(arg, c, res);
    swap = zk; zk = zn; zn = swap;
    for (live = 0, l = 0; l < W; ++l) live += zk[{bad} * W + l] == 0;
    if (!live) {{ ++k; break; }}
  }}
  for (i = 0; i < {nz} * W; ++i) z_end[i] = zk[i];
  return k;
}}
"""


def recorded_size(layout: RunLayout) -> int:
    """Entries per recorded sample: the blocks :data:`RECORDED` of ``z``."""
    return sum(layout.sample.sizes[layout.sample.names.index(b)] for b in RECORDED)


def _bad_index(layout: RunLayout) -> int:
    return layout.sample.slice("acc").start + accumulator_layout(layout.n).slice("bad").start


def _wiring(step: ca.Function, layout: RunLayout) -> str:
    return "\n".join(f"  arg[{i}] = constants[{layout.constants.index(port)}];"
                     for i, port in enumerate(step.name_in())
                     if port != "z" and not layout.port(port).per_step)


def _hoisted(step: ca.Function, layout: RunLayout, name: str, width: int = 1):
    """The step's source with what is the same at every step of a call hoisted out of it
    (:func:`~sim.engine.backends.codegen.hoisted_source`): the run's constant inputs and the
    entries of ``z`` every step passes through; and the C that leaves the per-step inputs
    unset while that part runs (it never reads them)."""
    z = step.index_in("z")
    constant = [i for i, port in enumerate(step.name_in())
                if port != "z" and not layout.port(port).per_step]
    entries = [(z, e) for e in passthrough_entries(step, z, step.index_out("z_next"))]
    source, size = hoisted_source(step, name, constant, entries, width)
    unset = "\n".join(f"  arg[{i}] = 0;" for i, port in enumerate(step.name_in())
                      if port != "z" and layout.port(port).per_step)
    return source, max(size, 1), unset


def _write(path: Path, text: str) -> None:
    Path(path).write_text(text)


def write_driver_source(path: Path, name: str, step: ca.Function, layout: RunLayout) -> None:
    """Write the scalar step ``<name>_step`` and the driver ``<name>_drive`` to ``path``."""
    per_step = []
    for i, port in enumerate(step.name_in()):
        if port != "z" and layout.port(port).per_step:
            per_step.append(f"    arg[{i}] = w ? w + k * {layout.port(port).rows} : 0;")
    record, offset, width = [], 0, recorded_size(layout)
    for block in RECORDED:
        s = layout.sample.slice(block)
        if s.stop > s.start:
            record.append(f"        for (i = 0; i < {s.stop - s.start}; ++i) "
                          f"rec_z[saved_z * {width} + {offset} + i] = zn[{s.start} + i];")
        offset += s.stop - s.start
    source, size, unset = _hoisted(step, layout, f"{name}_step")
    driver = _SCALAR.format(
        name=name, nz=layout.sample.size, nu=layout.n, n_in=step.n_in(),
        z_arg=step.index_in("z"), wiring=_wiring(step, layout), per_step="\n".join(per_step),
        record="\n".join(record), bad=_bad_index(layout), nc=size, no_step_input=unset)
    _write(path, _HEADER + source + driver)


def write_lanes_source(path: Path, name: str, step: ca.Function, layout: RunLayout, width: int,
                       math: str) -> None:
    """Write the W-lane step and the driver ``<name>_drive_lanes`` to ``path``."""
    per_step, nw = [], 0
    for i, port in enumerate(step.name_in()):
        if port != "z" and layout.port(port).per_step:
            nw = layout.port(port).rows
            per_step.append(f"    for (l = 0; l < W; ++l) for (i = 0; i < {nw}; ++i) "
                            f"wk[i * W + l] = w && w[l] ? w[l][k * {nw} + i] : 0;")
            per_step.append(f"    arg[{i}] = wk;")
    source, size, unset = _hoisted(step, layout, f"{name}_step", width)
    driver = _LANES.format(
        name=name, nz=layout.sample.size, nu=layout.n, n_in=step.n_in(), nw_or_1=max(1, nw),
        z_arg=step.index_in("z"), wiring=_wiring(step, layout), per_step="\n".join(per_step),
        bad=_bad_index(layout), nc=size, no_step_input=unset)
    _write(path, _HEADER + vector_preamble(width, math) + source + driver)

"""``python -m bench.export_timing``: ns per ``<prefix>_step`` of each exported law.

For each law on arm2 (and UR5 and Panda, derived from example-robot-data into a temporary
folder, when it is installed), exported under the lab profile (``lab_2dof`` on arm2,
``lab_any_arm`` on the URDF arms: 1 kHz, one period of delay, a 14-bit encoder, a 200 Hz
rate filter), in double and in float32: a C program (the export's Makefile flags, the
engine's ``-O3 -ffp-contract=off``) first runs the harness's closed loop of Case I for
:data:`PERIODS` control periods and records the controller's inputs at every control
instant, then times ``<prefix>_step`` over those recorded inputs (from ``<prefix>_init``,
in order, as on the robot) and, as the baseline of the same run, one RK4 step of the plant
at the study's dt over the recorded states. Best of :data:`ROUNDS` rounds each, alternated.
Prints ns per call, the fraction of a 1 kHz budget (1 ms) it uses and its ratio to the
plant's RK4 step; writes ``bench/export_timing.json``.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
import warnings
from pathlib import Path

__all__ = ["main", "measure"]

OUT = Path(__file__).resolve().parent / "export_timing.json"
PERIODS = 1000
ROUNDS = 7
BUDGET_NS = 1e6  # 1 kHz

TIMING = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include <math.h>
#include "{prefix}.h"

#define N {PREFIX}_N
#define PERIODS {periods}
#define ROUNDS {rounds}
#define PERIOD_STEPS {period_steps}
static const double h_p[{p_size}] = {p};
static const double h_hw[{hw_size}] = {hw};
static const double h_x0[2 * N] = {x0};
{plant_body}
static {prefix}_real qs[PERIODS][N], dqs[PERIODS][N], rq[PERIODS][N], rdq[PERIODS][N],
    rddq[PERIODS][N];
static double xs[PERIODS][2 * N], us[PERIODS][N];

static double now(void) {{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}}

int main(void) {{
    double x[2 * N], x_next[2 * N], u[N], q_ref[N], dq_ref[N], ddq_ref[N];
    {prefix}_real tau[N];
    {prefix}_state s;
    const double *arg[4];
    double *res[1];
    double best_step = 1e300, best_plant = 1e300, t0, sink = 0;
    int j, k, i, r;
    for (i = 0; i < 2 * N; ++i) x[i] = h_x0[i];
    for (j = 0; j < PERIODS; ++j) {{  /* record the controller's inputs along the closed loop */
        {prefix}_reference(j * PERIOD_STEPS * {dt}, q_ref, dq_ref, ddq_ref);
        for (i = 0; i < N; ++i) {{
            qs[j][i] = ({prefix}_real)x[i]; dqs[j][i] = ({prefix}_real)x[N + i];
            rq[j][i] = ({prefix}_real)q_ref[i]; rdq[j][i] = ({prefix}_real)dq_ref[i];
            rddq[j][i] = ({prefix}_real)ddq_ref[i];
        }}
        if (j == 0) {prefix}_init(&s, qs[0], dqs[0], rq[0], rdq[0], rddq[0]);
        {prefix}_step(&s, qs[j], dqs[j], rq[j], rdq[j], rddq[j], tau);
        for (i = 0; i < N; ++i) u[i] = (double)tau[i];
        for (i = 0; i < 2 * N; ++i) xs[j][i] = x[i];
        for (i = 0; i < N; ++i) us[j][i] = u[i];
        for (k = 0; k < PERIOD_STEPS; ++k) {{
            arg[0] = x; arg[1] = u; arg[2] = h_p; arg[3] = h_hw; res[0] = x_next;
            h_plant(arg, res);
            for (i = 0; i < 2 * N; ++i) x[i] = x_next[i];
        }}
    }}
    for (r = 0; r < ROUNDS; ++r) {{
        {prefix}_init(&s, qs[0], dqs[0], rq[0], rdq[0], rddq[0]);
        t0 = now();
        for (j = 0; j < PERIODS; ++j) {{
            {prefix}_step(&s, qs[j], dqs[j], rq[j], rdq[j], rddq[j], tau);
            sink += tau[0];
        }}
        t0 = (now() - t0) / PERIODS;
        if (t0 < best_step) best_step = t0;
        t0 = now();
        for (j = 0; j < PERIODS; ++j) {{
            arg[0] = xs[j]; arg[1] = us[j]; arg[2] = h_p; arg[3] = h_hw; res[0] = x_next;
            h_plant(arg, res);
            sink += x_next[0];
        }}
        t0 = (now() - t0) / PERIODS;
        if (t0 < best_plant) best_plant = t0;
    }}
    printf("%.3f %.3f %d\n", best_step, best_plant, sink != sink);
    return 0;
}}
"""


def measure(model, law: str, profile, single: bool, folder: Path) -> dict:
    """``{"step_ns", "plant_ns", "budget", "vs_plant", "state_bytes"}`` of ``law`` on
    ``model`` exported into ``folder`` (see the module docstring)."""
    from sim.core.scenarios import cases_for
    from sim.engine.settings import SimulationSettings
    from sim.export.c_body import function_body
    from sim.export.c_source import c_array, c_number
    from sim.export.harness import ENGINE_FLAGS, WARNINGS
    from sim.export.spec import ExportSpec
    from sim.export.write import write_export

    spec = ExportSpec(model=model, controller=law, profile=profile,
                      settings=SimulationSettings(dt=1e-4, duration=1.0),
                      scenario=cases_for(model)["I"], prefix=law, single=single)
    export = write_export(spec, folder)
    f = export.functions
    source = TIMING.format(prefix=law, PREFIX=law.upper(), periods=PERIODS, rounds=ROUNDS,
                           period_steps=f.period_steps, p_size=max(1, f.p.size), p=c_array(f.p),
                           hw_size=f.hw.size, hw=c_array(f.hw), x0=c_array(f.x0),
                           dt=c_number(f.dt),
                           plant_body=function_body(f.plant, "h_plant", "double", False))
    (folder / "timing.c").write_text(source)
    exe = folder / "timing"
    subprocess.run(["gcc", *WARNINGS, *ENGINE_FLAGS, f"-I{folder}", str(folder / "timing.c"),
                    str(folder / f"{law}.c"), "-o", str(exe), "-lm"], check=True,
                   capture_output=True, text=True)
    step_ns, plant_ns, _ = subprocess.run([str(exe)], check=True, capture_output=True,
                                          text=True).stdout.split()
    step_ns, plant_ns = float(step_ns), float(plant_ns)
    return {"step_ns": step_ns, "plant_ns": plant_ns, "budget": step_ns / BUDGET_NS,
            "vs_plant": step_ns / plant_ns, "state_bytes": export.state_bytes}


def _arms(root: Path, urdf: bool) -> dict:
    from sim.core.model import load_model
    from sim.engine.hardware import load_profile

    arms = {"arm2": (load_model("arm2"), load_profile("lab_2dof"))}
    if urdf:
        try:
            from bench.pinocchio_reference import REAL_ARMS, ROBOTS
            from derive.codegen.chain import write_urdf_model
        except ImportError as err:  # example-robot-data is a development dependency
            print(f"UR5 and Panda left out: {err}")
            return arms
        for name in ("ur5", "panda"):
            path, tip = REAL_ARMS[name]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # Panda's URDF has non-URDF attributes
                write_urdf_model(ROBOTS / path, root / name, tip=tip)
            arms[name] = (load_model(root / name), load_profile("lab_any_arm"))
    return arms


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.export_timing", description=__doc__)
    parser.add_argument("--arm2-only", action="store_true", help="leave out UR5 and Panda")
    parser.add_argument("--out", type=Path, default=OUT, help=f"results file (default {OUT})")
    args = parser.parse_args(argv)
    from bench.timing import machine_info
    from sim.controllers import names

    rows = []
    with tempfile.TemporaryDirectory(prefix="armctl-export-timing-") as tmp:
        root = Path(tmp)
        for arm, (model, profile) in _arms(root, not args.arm2_only).items():
            for law in names():
                for single in (False, True):
                    folder = root / f"{arm}-{law}-{'f32' if single else 'f64'}"
                    folder.mkdir()
                    row = {"arm": arm, "law": law, "real": "float" if single else "double",
                           **measure(model, law, profile, single, folder)}
                    rows.append(row)
                    print(f"{arm:6s} {law:16s} {row['real']:6s} {row['step_ns']:9.1f} ns per "
                          f"step = {100 * row['budget']:.3f} % of 1 kHz, "
                          f"{row['vs_plant']:.2f} x the plant's RK4 step "
                          f"({row['plant_ns']:.1f} ns), state {row['state_bytes']} B",
                          flush=True)
    args.out.write_text(json.dumps({"rows": rows, "periods": PERIODS, "rounds": ROUNDS,
                                    "budget_ns": BUDGET_NS, "machine": machine_info(),
                                    "command": "python -m bench.export_timing"}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

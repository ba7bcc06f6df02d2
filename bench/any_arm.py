"""``python -m bench.any_arm``: every law on real arms of example-robot-data, into docs/any-arm.md.

For each arm: derive it from its URDF (``python -m derive --urdf``), print the stability
check (``armctl check``), run ``armctl compare`` with its defaults (every law, the cases
fitted to the limits, 10 s at 1e-4 s) in the ideal loop and under ``profiles/lab_any_arm.toml``
(the drives' own effort limits, a 1 kHz loop with one period of delay, a 14-bit encoder),
and tabulate per law: completed runs, the MSE and ECI summed over joints and cases, the
torque's total variation per second (chattering), and the slowest settling of a stepped
joint. Takes about 15 minutes on 2 cores; ``--arms`` and ``--duration`` cut it down.

The designs (each law's ``SPEC.arm_design``, :mod:`sim.controllers.arm_design`): every
law cancels the model's own gravity where it uses the model, and its joint friction at the
reference velocity ``w = dq_r + 10 e`` (the Coulomb part saturated within a band the loop's
lag holds: ``sim.controllers.model_terms``); ISMC and OISMC switch with ``delta = 1.2 x 3
N m`` inside a boundary layer sized to the loop's timing (the step, or the profile's period
plus its delay and rate filter) and the rows of ``M^-1``, ISMC starting on its surface; LQRT
and OISMC act on accelerations through ``M(q)`` with bandwidth weights (10 rad/s) about the
design pose (their poles at the bandwidth), with the discrete Riccati equation at the
profile's period when the law is sampled; LQRT acts on the state error and, beyond the
drives' effort limits, scales its whole feedback down (direction kept) without integrating;
super-twisting's gains are per joint from the rows of ``M^-1``, its twisting linear inside
the layer the loop's timing holds; computed torque places each
joint's error at 10 rad/s, critically damped.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from bench.pinocchio_reference import ROBOTS

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "any-arm.md"
#: name -> (URDF below example-robot-data's robots/, --tip)
ARMS = {"ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
        "ur10": ("ur_description/urdf/ur10_robot.urdf", "tool0"),
        "ur3": ("ur_description/urdf/ur3_robot.urdf", "tool0"),
        "panda": ("panda_description/urdf/panda.urdf", "panda_link8"),
        "panda_finger": ("panda_description/urdf/panda.urdf", "panda_leftfinger"),
        "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
        "xarm7": ("xarm_description/urdf/xarm7.urdf", "link7"),
        "z1": ("z1_description/urdf/z1.urdf", "link06"),
        "so101": ("so_arm_description/urdf/so101.urdf", "gripper_link")}
PROFILE = "lab_any_arm"


def _run(args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT)


def _tv_rate(folder: Path, run: dict) -> float:
    """Total variation of the applied torque per second, summed over joints (N m/s)."""
    import numpy as np

    with np.load(folder / run["trajectory"]) as data:
        u, t = data["u"], data["t"]
    return float(np.abs(np.diff(u, axis=0)).sum() / max(t[-1] - t[0], 1e-12))


def _summary(results: dict, folder: Path) -> dict:
    """Per law: runs completed, MSE and ECI summed, TV(u)/s summed, slowest settling."""
    out = {}
    for run in results["runs"]:
        row = out.setdefault(run["controller"], {"runs": 0, "completed": 0, "mse": 0.0,
                                                 "eci": 0.0, "tv": 0.0, "settle": 0.0,
                                                 "unsettled": 0, "diverged": []})
        row["runs"] += 1
        if run["error"]:
            row["diverged"].append(f"case {run['case']}")
            continue
        row["completed"] += 1
        row["mse"] += sum(run["mse"])
        row["eci"] += sum(run["eci"])
        row["tv"] += _tv_rate(folder, run)
        for step in (run.get("step") or {}).values():
            if step["settling_time"] is None:
                row["unsettled"] += 1
            else:
                row["settle"] = max(row["settle"], step["settling_time"])
    return out


def _table(summary: dict) -> list[str]:
    lines = ["| law | completed | MSE, joints and cases summed (rad²) | ECI summed (N² m² s) | "
             "TV(u)/s summed (N m/s) | slowest settling (s) |", "|---|---|---|---|---|---|"]
    for law, r in summary.items():
        settle = f"{r['settle']:.2f}" + (f" ({r['unsettled']} joints unsettled)"
                                         if r["unsettled"] else "")
        done = f"{r['completed']}/{r['runs']}" + (
            f" (diverged: {', '.join(r['diverged'])})" if r["diverged"] else "")
        lines.append(f"| {law} | {done} | {r['mse']:.4g} | {r['eci']:.4g} | {r['tv']:.4g} | "
                     f"{settle} |")
    return lines


def _verdict(summary: dict | None, law: str) -> str:
    """One cell of the summary: completed and settled, how many joints did not settle, or
    which cases diverged."""
    if summary is None:
        return "refused"
    r = summary.get(law)
    if r is None:
        return "-"
    if r["diverged"]:
        return "diverged: " + ", ".join(c.replace("case ", "") for c in r["diverged"])
    return f"{r['unsettled']} unsettled" if r["unsettled"] else "ok"


def _overview(rows: dict) -> list[str]:
    """Per arm and law: the ideal loop's verdict / the lab profile's."""
    order = _law_order()
    laws = sorted({law for per in rows.values() for s in per if s for law in s},
                  key=lambda name: order.index(name) if name in order else len(order))
    lines = ["| arm | " + " | ".join(laws) + " |", "|---|" + "---|" * len(laws)]
    for arm, (ideal, lab) in rows.items():
        lines.append(f"| {arm} | " + " | ".join(f"{_verdict(ideal, law)} / {_verdict(lab, law)}"
                                                 for law in laws) + " |")
    return lines


def _law_order() -> list[str]:
    from sim.controllers import names

    return names()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.any_arm", description=__doc__)
    parser.add_argument("--arms", nargs="+", default=list(ARMS), choices=list(ARMS))
    parser.add_argument("--duration", default="10")
    parser.add_argument("--out", type=Path, default=DOC)
    args = parser.parse_args(argv)
    sections, overview = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for arm in args.arms:
            urdf, tip = ARMS[arm]
            folder = Path(tmp) / arm
            done = _run(["-m", "derive", "--urdf", str(ROBOTS / urdf), "--tip", tip,
                         "--out", str(folder)])
            if done.returncode:
                sections.append(f"## {arm}\n\nderive failed: {done.stderr.strip()[-300:]}\n")
                continue
            check = _run(["-m", "armctl", "check", "--model", str(folder)])
            parts = [f"## {arm}", "", "`armctl check` (the prediction):", "", "```",
                     check.stdout.strip(), "```", ""]
            verdicts = []
            for label, extra in (("ideal loop", []), (f"`--hardware {PROFILE}`",
                                                      ["--hardware", PROFILE])):
                out = Path(tmp) / f"{arm}-{len(extra)}"
                run = _run(["-m", "armctl", "compare", "--model", str(folder), "--duration",
                            args.duration, "--no-plots", "--quiet", "--out", str(out), *extra])
                if run.returncode:
                    parts += [f"{label}: refused or failed: {run.stderr.strip()[-400:]}", ""]
                    verdicts.append(None)
                    continue
                results = json.loads((out / "results.json").read_text())
                summary = _summary(results, out)
                verdicts.append(summary)
                parts += [f"{label} ({results['config']['joints']} joints, "
                          f"{len(results['runs'])} runs, {args.duration} s):", "",
                          *_table(summary), ""]
            overview[arm] = tuple(verdicts)
            sections.append("\n".join(parts))
            print(f"{arm}: done", file=sys.stderr)
    header = (Path(__file__).read_text().split('"""')[1].strip())
    text = ("# Control on any arm: every law on real arms\n\n"
            "Written by `python -m bench.any_arm` (`make any-arm`); do not edit by hand. "
            + header.split("\n", 1)[1].strip() + "\n\n"
            "What the check does not cover (large motions, switching terms, saturation): "
            "`sim/engine/stability.py`.\n\n"
            "## Overview\n\nPer arm and law, the ideal loop / the lab profile: `ok` (every run "
            "completed, every stepped joint settled to 2 % within the horizon), how many "
            "stepped joints did not settle, or the cases that diverged.\n\n"
            + "\n".join(_overview(overview)) + "\n\n" + "\n".join(sections))
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

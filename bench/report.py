"""Turn the benchmark's results into the printed report, the targets and results.json."""
from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

__all__ = ["TARGETS", "add_ratios", "evaluate_targets", "format_report", "write_json"]

#: (key, description, limit)
TARGETS = (
    ("engine_vs_c", "engine warm <= 1.3x hand-written C per step", 1.3),
    ("numpy_vs_engine", "engine warm >= 300x faster than the NumPy loop", 300.0),
    ("batch_seconds", "1,000-run batch of 10 s runs with metrics <= 30 s", 30.0),
)

ENGINE_ROW = "engine warm (runs only)"
C_ROW = "hand-written C"
KERNEL_ROW = "engine step kernel in C loop"


def _row(results: dict, method: str) -> dict | None:
    return next((r for r in results["rows"] if r["method"] == method), None)


def add_ratios(results: dict) -> None:
    """Per row, ns per step relative to the C loop and to the engine (warm, runs only)."""
    c, eng = _row(results, C_ROW), _row(results, ENGINE_ROW)
    for row in results["rows"]:
        row["vs_c"] = row["ns_per_step"] / c["ns_per_step"] if c else None
        row["vs_engine_warm"] = row["ns_per_step"] / eng["ns_per_step"] if eng else None


def evaluate_targets(results: dict) -> list[dict]:
    """PASS/FAIL of each target (``None`` value: not measured)."""
    eng, c, npy = (_row(results, m) for m in (ENGINE_ROW, C_ROW, "NumPy loop"))
    batch = results.get("batch", {})
    full_batch = batch.get("runs") == 1000 and math.isclose(batch.get("duration_s", 0), 10.0)
    values = {
        "engine_vs_c": eng["ns_per_step"] / c["ns_per_step"] if eng and c else None,
        "numpy_vs_engine": npy["ns_per_step"] / eng["ns_per_step"] if eng and npy else None,
        "batch_seconds": batch.get("total_s"),
    }
    out = []
    for key, text, limit in TARGETS:
        value = values[key]
        if value is None:
            verdict = "NOT MEASURED"
        elif key == "batch_seconds" and not full_batch:
            verdict = "N/A"
        elif key == "numpy_vs_engine":
            verdict = "PASS" if value >= limit else "FAIL"
        else:
            verdict = "PASS" if value <= limit else "FAIL"
        note = ""
        if key == "batch_seconds" and not full_batch and value is not None:
            note = f"(smoke run: {batch['runs']} runs of {batch['duration_s']:g} s, not the target's)"
        out.append({"target": key, "description": text, "limit": limit, "value": value,
                    "verdict": verdict, "note": note})
    return out


def _fmt(value, spec: str, none: str = "-") -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return none
    return format(value, spec)


def _note(row: dict, full_s: float) -> str:
    if row["scaled_from_steps"]:
        return f"scaled from {row['horizon_s']:g} s to {full_s:g} s; {row['note']}"
    return row["note"]


def _table(results: dict) -> list[str]:
    full = results["options"]["duration"]
    head = (f"{'method':<30} {'horizon simulated':>17} {'study s':>10} {'ns/step':>10} "
            f"{'vs C':>8} {'vs engine':>10}  note")
    lines = [f"Nine-run study (3 controllers x 3 cases), dt = {results['options']['dt']:g} s, "
             f"{full:g} s per run ({results['steps_per_run']:,} RK4 steps per run)", head,
             "-" * len(head)]
    for r in results["rows"]:
        lines.append(f"{r['method']:<30} {r['horizon_s']:>15g} s {r['study_s']:>10.3f} "
                     f"{r['ns_per_step']:>10.1f} {_fmt(r['vs_c'], '.2f'):>8} "
                     f"{_fmt(r['vs_engine_warm'], '.2f'):>10}  {_note(r, full)}")
    return lines


def _per_run(results: dict) -> list[str]:
    N = results["steps_per_run"]
    cold = results.get("engine_cold", {}).get("runs", {})
    warm = results.get("engine_warm", {}).get("runs", {})
    c = results.get("c_loop", {}).get("runs", {})
    kern = results.get("engine_step_kernel", {}).get("runs", {})
    lines = ["Per run (best of rounds; ns per step)",
             f"{'run':<10} {'cold 1st run s':>14} {'engine':>8} {'kernel':>8} {'C':>8} "
             f"{'engine/C':>9} {'kernel/C':>9}"]
    for label, w in warm.items():
        e, cc = w["best"] / N * 1e9, c[label]["best"] / N * 1e9
        k = kern[label]["best"] / N * 1e9 if label in kern else float("nan")
        lines.append(f"{label:<10} {cold.get(label, float('nan')):>14.4f} {e:>8.1f} {k:>8.1f} "
                     f"{cc:>8.1f} {e / cc:>9.2f} {k / cc:>9.2f}")
    return lines


def _agreement(results: dict) -> list[str]:
    agree = results.get("agreement", {})
    tol = agree.get("tolerance_rad", 1e-9)
    lines = [f"Agreement with the engine (max |q - q_engine| over the nine runs, tolerance {tol:g} rad)",
             f"{'method':<26} {'horizon':>9} {'max |dq| rad':>13} {'bitwise':>8} "
             f"{'<= tol':>7} {'shortest agreeing horizon':>26}  worst run"]
    for name, entry in agree.items():
        if not isinstance(entry, dict) or "summary" not in entry:
            continue
        s = entry["summary"]
        lines.append(f"{name:<26} {s['horizon_s']:>8g}s {s['max_abs_dq']:>13.3e} "
                     f"{s['bitwise_runs']:>4}/{s['runs']:<3} {'yes' if s['all_agree'] else 'no':>7} "
                     f"{s['shortest_agree_horizon_s']:>25g}s  {s['worst_run']}")
    sens = agree.get("C, q1(0) + 1e-15 rad")
    if sens:
        lines.append("  roundoff sensitivity (C with q1(0) moved by 1e-15 rad), per run: "
                     "max |dq| / first time above tolerance")
        for label, r in sens["runs"].items():
            first = "never" if r["first_excess_s"] is None else f"{r['first_excess_s']:.4f} s"
            lines.append(f"    {label:<10} {r['max_abs_dq']:.3e} rad / {first}")
    margins = results.get("switching_margin")
    if margins:
        lines.append("  sign(s) margins: s at t = 0, min |s_k| over the later control instants "
                     "(per link), sign changes of s (chattering)")
        for label, m in margins.items():
            mins = ", ".join(f"{v:.2e}" for v in m["min_abs_s"])
            s0 = ", ".join(f"{v:.3g}" for v in m["s0"])
            lines.append(f"    {label:<10} s0 = [{s0}]; min |s| = [{mins}] at t = "
                         f"[{', '.join(f'{v:.4f}' for v in m['at_s'])}] s; "
                         f"sign changes {m['sign_changes']}; later exact zeros {m['exact_zeros']}")
    xi = results.get("xi_check")
    if xi:
        worst = max(v["max_abs_dxi_rows_1_to_N"] for v in xi.values())
        bad0 = [k for k, v in xi.items() if not v["row0_equal"]]
        unwritten = {k: v["z0_entries"] - v["z0_entries_written_by_engine"] for k, v in xi.items()
                     if v["z0_entries_written_by_engine"] < v["z0_entries"]}
        lines.append(f"  controller states xi (C vs engine), samples 1..N: max |dxi| = {worst:.3e}")
        if unwritten:
            lines.append(f"  NOTE engine leaves {sorted(set(unwritten.values()))} of z0's entries "
                         f"unwritten (structural zeros of init) in {sorted(unwritten)}: "
                         f"Trajectory.xi[0] is uninitialised np.empty memory"
                         + (f"; it differed from 0 in {bad0}" if bad0 else ""))
    return lines


def _scaling(results: dict) -> list[str]:
    lines = ["Scaling (engine warm, ISMC, Case I)",
             f"{'duration':>9} {'steps':>10} {'best s':>9} {'ns/step':>9} {'work MB':>8} "
             f"{'page faults/run':>16}  Simulator construction s"]
    for r in results.get("scaling", []):
        lines.append(f"{r['duration_s']:>8g}s {r['steps']:>10,} {r['run']['best']:>9.4f} "
                     f"{r['ns_per_step']:>9.1f} {r.get('work_vector_mb', float('nan')):>8.1f} "
                     f"{min(r.get('minor_page_faults') or [0]):>16,}  "
                     f"{r['build_s']:.2f} ({r['backend']})")
    return lines


def _batch(results: dict) -> list[str]:
    b = results.get("batch")
    if not b:
        return []
    return [f"Batch: {b['runs']} {b['controller']} runs of {b['duration_s']:g} s at dt = {b['dt']:g} s, "
            f"masses +-{b['mass_spread'] * 100:g} % (seed {b['seed']}), {b['threads']} threads, "
            f"metrics in reduce: {b['total_s']:.2f} s total, {b['ms_per_run']:.1f} ms/run, "
            f"{b['ns_per_step']:.1f} ns/step, {b['finite_runs']}/{b['runs']} finite"]


def _processes(results: dict) -> list[str]:
    lines = []
    rss = results.get("peak_rss", {})
    if "error" in rss:
        lines.append(f"Peak RSS: failed: {rss['error'][-300:]}")
    elif rss:
        lines.append(f"Peak RSS of one {rss['duration_s']:g} s run (fresh interpreter, VmHWM): "
                     f"{rss['after']['vm_hwm_mb']:.1f} MB, RSS before the run "
                     f"{rss['before']['vm_rss_mb']:.1f} MB (+{rss['increase_mb']:.1f} MB for the run); "
                     f"trajectory arrays x+u {rss['x_u_arrays_mb']:.1f} MB, all outputs "
                     f"{rss['output_arrays_mb']:.1f} MB, work vector {rss['work_vector_mb']:.1f} MB")
    cmp_ = results.get("sim_compare", {})
    if cmp_.get("status", "").startswith("skipped"):
        lines.append(f"sim.compare: {cmp_['status']}")
    elif cmp_:
        parts = []
        for key in ("cold", "warm"):
            r = cmp_[key]
            text = f"{r['seconds']:.1f} s" if r.get("seconds") is not None else "n/a"
            if r.get("returncode") not in (0, None) or "error" in r:
                text += f" (exit {r.get('returncode')}: {r.get('error', '')[-200:]})"
            parts.append(f"{key} {text}")
        lines.append("python -m sim.compare --no-plots (whole process): " + ", ".join(parts))
    return lines


def format_report(results: dict) -> str:
    """The full printed report."""
    lines = _table(results) + [""]
    cold = results.get("engine_cold", {})
    if cold:
        per = ", ".join(f"{k} {v['construct_s']:.2f} s" for k, v in cold["setup"].items())
        lines.append(f"Engine cold construction (graph + C + gcc + load) per controller: {per}")
    vm = results.get("engine_vm", {})
    if vm:
        lines.append(f"Engine VM graph construction: {vm['setup_s']:.2f} s for 3 controllers")
    lines += [""] + _per_run(results) + [""] + _agreement(results) + [""] + _scaling(results) + [""] + _batch(results)
    lines += _processes(results) + ["", "Targets"]
    for t in results.get("targets", []):
        value = _fmt(t["value"], ".3g")
        lines.append(f"  {t['verdict']:<5} {t['description']}: measured {value} {t['note']}")
    eng, c, kern = (_row(results, m) for m in (ENGINE_ROW, C_ROW, KERNEL_ROW))
    if eng and c and kern:
        lines.append(f"  decomposition: engine/C = (kernel/C {kern['ns_per_step'] / c['ns_per_step']:.2f})"
                     f" x (engine/kernel {eng['ns_per_step'] / kern['ns_per_step']:.2f}); the second "
                     "factor is the horizon function around the same step (sim/driver.py loop)")
    return "\n".join(lines)


def _clean(value):
    """JSON-safe: NaN and infinities become None, numpy scalars plain numbers."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(results: dict, path: Path) -> None:
    """Write ``results`` to ``path`` atomically (temporary file, then ``os.replace``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would outlive the replace
        with os.fdopen(fd, "w") as fh:
            json.dump(_clean(results), fh, indent=2, sort_keys=False)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise

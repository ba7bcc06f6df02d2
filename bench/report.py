"""Turn the benchmark's results into the targets of issues 14 and 23, the printed report and
results.json.

A whole process is stated both ways: its wall time (per machine: ``sim.compare`` and
``sim.robustness`` run two threads, and ``armctl compare`` draws in two processes) and its
CPU time (user + system of every thread and child process: per core). A ratio against the
hand-written C is per core when the C runs on one thread and the process's CPU time is
divided by it; each target's text says which it is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from bench.targets.whole_job import BARE, HELP, NUMPY_IMPORT
from bench.targets.with_figures import COLD, REPORT, WARM_NEW, WARM_OWN

__all__ = ["TARGETS", "evaluate_targets", "format_report", "write_json", "write_text", "fmt",
           "lookup"]


@dataclass(frozen=True)
class Target:
    """One target (of issue 14, or of issue 23 when its key starts with ``23.``):
    ``value(results) -> (value, note)`` against ``limit``."""

    key: str
    text: str
    limit: float | None
    unit: str
    higher_is_better: bool = False
    quick_valid: bool = True        # whether a --quick run measures the target's workload


def fmt(value, spec: str = ".3g", none: str = "-") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return none
    return format(value, spec)


TARGETS = (
    Target("1a", "sim.compare --no-plots, 40 s minus 10 s per step, wall (per machine) vs the "
           "hand-written C per step", 2.0, "x"),
    Target("1b", "the study's measures in the compiled loop, per sample", 10.0, "ns"),
    Target("1c", "the gravity floor, per sample", 10.0, "ns"),
    Target("1d", "warm 10 s study (sim.compare --no-plots) as a whole process, wall (per "
           "machine)", 1.2, "s", quick_valid=False),
    Target("1e", "python -m sim.compare --help as a whole process", 0.3, "s"),
    Target("2", "the kernel (ISMC, measures in the loop, the model as derived) vs the best "
           "scalar C, per core", 1.3, "x"),
    Target("3a", "batch: lanes math=fast, RK4 steps/s per core vs the scalar C "
           "(robustness workload)", 2.0, "x", higher_is_better=True),
    Target("3b", "batch: lanes math=exact, RK4 steps/s per core vs the scalar C", 2.0, "x",
           higher_is_better=True),
    Target("3c", "exact lanes equal the scalar C (and the engine, the model as derived) bit for "
           "bit on that workload", 1.0,
           "share of runs", higher_is_better=True),
    Target("4a", "python -m sim.robustness (defaults) as a whole process, wall (per machine)",
           60.0, "s", quick_valid=False),
    Target("4b", "python -m sim.tune (defaults) as a whole process, wall (per machine)", 90.0, "s",
           quick_valid=False),
    Target("4c", "sim.robustness results equal with --threads 1, --threads 2, --scheduler", 1.0,
           "all equal", higher_is_better=True),
    Target("4d", "the tuner's batches (run_batch) equal with 1 and 2 threads", 1.0, "all equal",
           higher_is_better=True),
    Target("5", "large arms: scalar and batch ns/step of the 6- and 7-joint URDF arms", None, ""),
    Target("23.1a", "armctl compare with figures, animation and report, warm, into a new "
           "folder, wall (per machine)", 3.0, "s", quick_valid=False),
    Target("23.1b", "the same into its own folder (its drawings current, copied in), wall (per "
           "machine)", 3.0, "s", quick_valid=False),
    Target("23.1c", "armctl compare with figures, animation and report, cold cache, wall (per "
           "machine)", 12.0, "s", quick_valid=False),
    Target("23.1d", "armctl report DIR, every drawing current, wall (per machine)", 1.0, "s",
           quick_valid=False),
    Target("23.2a", "the whole job per core: sim.compare --no-plots, 40 s minus 10 s, CPU per "
           "step vs the single-thread hand-written C (same nine runs, measures, trajectory kept)",
           1.3, "x"),
    Target("23.2a+", "the same against the single-thread C doing the same work: its loop and "
           "the same trajectory files written, CRC-32'd and SHA-256'd (timed on the long run's "
           "files in this run)", 1.3, "x"),
    Target("23.2b", "sim.robustness (defaults) per core: the C's ns per run-step over the "
           "process's CPU ns per run-step", 3.0, "x", higher_is_better=True, quick_valid=False),
    Target("23.2c", "python -m sim.robustness (defaults), wall (per machine)", 30.0, "s",
           quick_valid=False),
    Target("23.2d", "python -m sim.tune (defaults), wall (per machine)", 45.0, "s",
           quick_valid=False),
)


def lookup(results: dict, *path):
    """``results[path[0]][path[1]]...``, or None where a key is missing."""
    value = results
    for key in path:
        if not isinstance(value, dict) or key not in value:
            return None
        value = value[key]
    return value


def _values(results: dict) -> dict:
    """``{target key: (value or None, note)}``."""
    k, wj, lanes = (results.get(s, {}) for s in ("kernel", "whole_job", "lanes"))
    out = {}
    c_ns = wj.get("c_ns_per_step")
    short, long_ = (f"{d:g} s" for d in results["options"]["compare_durations"])
    q = wj.get("marginal_wall_vs_c_quartiles") or (None, None)
    out["1a"] = (wj.get("marginal_wall_vs_c"),
                 f"median of {wj.get('rounds')} rounds [quartiles {fmt(q[0], '.2f')}, "
                 f"{fmt(q[1], '.2f')}]; best rounds: {fmt(wj.get('marginal_wall_ns_per_step'), '.0f')}"
                 f" ns/step wall, {fmt(wj.get('marginal_cpu_ns_per_step'), '.0f')} CPU (CPU ratio "
                 f"{fmt(wj.get('marginal_cpu_vs_c'), '.2f')}x; sim.compare runs 2 threads), C "
                 f"{fmt(c_ns, '.0f')} ns/step (trajectory kept; "
                 f"{fmt(wj.get('c_measures_only_ns_per_step'), '.0f')} without)", tuple(q))
    m = k.get("measures_ns_per_sample", {})
    groups = m.get("C by group", {})
    eng, c = lookup(m, "paired", "engine") or {}, lookup(m, "paired", "C") or {}
    out["1b"] = (m.get("engine"),
                 f"engine with minus without them, median of {m.get('pairs')} pairs "
                 f"[quartiles {fmt(eng.get('q1'), '.0f')}, {fmt(eng.get('q3'), '.0f')}] "
                 f"({lookup(k, 'instructions', 'step')} vs "
                 f"{lookup(k, 'instructions', 'step without measures')} instructions/step); "
                 f"the C's {fmt(m.get('C'), '.0f')} ns [{fmt(c.get('q1'), '.0f')}, "
                 f"{fmt(c.get('q3'), '.0f')}] (by group: "
                 + ", ".join(f"{g} {fmt(v, '.0f')}" for g, v in groups.items()) + ")",
                 (eng.get("q1"), eng.get("q3")))
    gf = results.get("gravity_floor", {})
    out["1c"] = (gf.get("ns_per_sample"), "compiled reduction, warm")
    out["1d"] = (lookup(wj, "best_wall_s", short), f"best of {wj.get('rounds')} (at {short})")
    hp = results.get("help", {})
    out["1e"] = (lookup(hp, HELP, "best"), f"{BARE} {fmt(lookup(hp, BARE, 'best'), '.3f')} s, "
                 f"{NUMPY_IMPORT} {fmt(lookup(hp, NUMPY_IMPORT, 'best'), '.3f')} s")
    q = k.get("kernel_vs_best_c_quartiles") or (None, None)
    out["2"] = (k.get("kernel_vs_best_c"),
                f"median of {k.get('pairs')} back-to-back pairs [quartiles {fmt(q[0], '.2f')}, "
                f"{fmt(q[1], '.2f')}] against {k.get('reference')}; best rounds: engine "
                f"{fmt(lookup(k, 'passes', 'flags', 'engine'), '.0f')} ns/step, C "
                f"{fmt(lookup(k, 'passes', 'flags', k.get('reference')), '.0f')} ns/step; with "
                f"trajectories kept {fmt(k.get('kept_vs_c_kept'), '.2f')}x",
                tuple(q))
    vs = lanes.get("vs_c", {})
    ns = lanes.get("ns_per_run_step", {})
    w = lanes.get("width")
    for key, mode in (("3a", "fast"), ("3b", "exact")):
        out[key] = (vs.get(f"engine lanes={mode}"),
                    f"W = {w}, {fmt(ns.get(f'engine lanes={mode}'), '.0f')} ns per run-step vs C "
                    f"{fmt(ns.get('C'), '.0f')}; scalar engine {fmt(vs.get('engine lanes=off'), '.2f')}x")
    agree = lookup(lanes, "agreement", "engine lanes=exact vs C") or {}
    fast = lookup(lanes, "agreement", "fast vs exact", "max_relative_difference") or {}
    runs = agree.get("runs")
    out["3c"] = (agree.get("bitwise_equal") / runs if runs else None,
                 f"{agree.get('bitwise_equal')}/{runs} runs; fast lanes differ from exact by "
                 f"<= {fmt(max(fast.values()) if fast else None, '.1e')} (relative, measures)")
    rob, tune = results.get("robustness", {}), results.get("tune", {})
    out["4a"] = (lookup(rob, "runs", "threads 2", "wall"), "--threads 2 (default), warm cache")
    out["4b"] = (lookup(tune, "run", "wall"),
                 f"{lookup(tune, 'run', 'evaluations')} candidates, warm cache")
    equal = rob.get("bitwise_equal_to_threads_2")
    out["4c"] = (None if not equal else float(all(equal.values())),
                 ", ".join(f"{mode}: {'equal' if v else 'DIFFERENT'}" for mode, v in (equal or {}).items()))
    bt = results.get("batch_threads", {})
    out["4d"] = (None if "bitwise_equal" not in bt else float(bt["bitwise_equal"]),
                 f"{bt.get('runs')} runs; sim.tune has no --threads/--scheduler")
    arms = results.get("large_arms", {})
    out["5"] = (None, arms.get("status", ""))
    out.update(_issue_23_values(results))
    return out


def _process(r: dict | None) -> str:
    """``wall W s, CPU C s`` of one timed process (C/W is how many cores it kept busy)."""
    if not r or r.get("wall") is None:
        return "not run" if not r else f"failed: {str(r.get('error', ''))[-120:]}"
    return f"wall {r['wall']:.2f} s, CPU {r['cpu']:.2f} s (per core)"


def robustness_per_core(results: dict) -> dict:
    """The robustness study per core: the hand-written C's ns per run-step on the robustness
    workload (the lanes section, one thread) against the whole process's CPU (and wall) ns
    per run-step; the lanes' kernel beside."""
    r = lookup(results, "robustness", "runs", "threads 2") or {}
    c_ns = lookup(results, "lanes", "ns_per_run_step", "C")
    lanes_ns = lookup(results, "lanes", "ns_per_run_step", "engine lanes=fast")
    steps = r.get("run_steps")
    if not steps or r.get("cpu") is None or c_ns is None:
        return {}
    cpu_ns, wall_ns = r["cpu"] / steps * 1e9, r["wall"] / steps * 1e9
    return {"c_ns": c_ns, "lanes_ns": lanes_ns, "cpu_ns": cpu_ns, "wall_ns": wall_ns,
            "vs_c_per_core": c_ns / cpu_ns, "vs_c_per_machine": c_ns / wall_ns,
            "runs": r.get("runs"), "run_steps": steps,
            "outside_kernel_ns": None if lanes_ns is None else cpu_ns - lanes_ns}


def _issue_23_values(results: dict) -> dict:
    out = {}
    wf = results.get("with_figures", {})
    wj = results.get("whole_job", {})
    short = f"{results['options']['compare_durations'][0]:g} s"
    no_plots = lookup(wj, "best_wall_s", short)
    for key, name in (("23.1a", WARM_NEW), ("23.1b", WARM_OWN), ("23.1c", COLD), ("23.1d", REPORT)):
        r = wf.get(name) or {}
        extra = (f"; the study without plots {fmt(no_plots, '.2f')} s (1d)"
                 if key in ("23.1a", "23.1b") else "")
        rounds = f"best of {wf.get('rounds')}, " if name not in (COLD,) else ""
        out[key] = (r.get("wall") if r.get("returncode") == 0 else None,
                    f"{rounds}{_process(r)}{extra}")
    q = wj.get("marginal_cpu_vs_c_quartiles") or (None, None)
    out["23.2a"] = (wj.get("marginal_cpu_vs_c"),
                    f"median of {wj.get('rounds')} rounds [quartiles {fmt(q[0], '.2f')}, "
                    f"{fmt(q[1], '.2f')}]; {fmt(wj.get('marginal_cpu_ns_per_step'), '.0f')} ns of CPU "
                    f"per step (best rounds) against the C's {fmt(wj.get('c_ns_per_step'), '.0f')}; "
                    f"per machine (wall) {fmt(wj.get('marginal_wall_vs_c'), '.2f')}x",
                    tuple(q))
    q = wj.get("marginal_cpu_vs_c_with_files_quartiles") or (None, None)
    fw = wj.get("file_work") or {}
    out["23.2a+"] = (wj.get("marginal_cpu_vs_c_with_files"),
                     f"median of {wj.get('rounds')} rounds [quartiles {fmt(q[0], '.2f')}, "
                     f"{fmt(q[1], '.2f')}]; the C with the files "
                     f"{fmt(wj.get('c_with_files_ns_per_step'), '.0f')} ns per extra step "
                     f"(its loop {fmt(wj.get('c_ns_per_step'), '.0f')}; "
                     f"{fmt(fw.get('bytes', 0) / 1e6, '.0f')} MB: write "
                     f"{fmt(fw.get('write_s'), '.3f')} s, CRC-32 {fmt(fw.get('crc32_s'), '.3f')} s, "
                     f"SHA-256 {fmt(fw.get('sha256_s'), '.3f')} s)", tuple(q))
    rob = robustness_per_core(results)
    out["23.2b"] = (rob.get("vs_c_per_core"),
                    f"C {fmt(rob.get('c_ns'), '.0f')} ns per run-step, the process "
                    f"{fmt(rob.get('cpu_ns'), '.0f')} ns of CPU ({fmt(rob.get('wall_ns'), '.0f')} "
                    f"wall: {fmt(rob.get('vs_c_per_machine'), '.2f')}x per machine) over "
                    f"{fmt(rob.get('runs'), ',')} runs; the lanes' kernel "
                    f"{fmt(rob.get('lanes_ns'), '.0f')} ns (3a)")
    r = lookup(results, "robustness", "runs", "threads 2") or {}
    out["23.2c"] = (r.get("wall") if r.get("returncode") == 0 else None,
                    f"--threads 2 (default), warm cache; {_process(r)}")
    t = lookup(results, "tune", "run") or {}
    out["23.2d"] = (t.get("wall") if t.get("returncode") == 0 else None,
                    f"{t.get('evaluations')} candidates, warm cache; {_process(t)}")
    return out


def evaluate_targets(results: dict) -> list[dict]:
    """PASS/FAIL per target, ``NOT MEASURED`` where a section did not run or failed, ``N/A``
    where a --quick run did not measure the target's workload, ``INCONCLUSIVE`` where the
    limit lies between the quartiles of a measured difference."""
    values = _values(results)
    quick = results["options"]["quick"]
    out = []
    for t in TARGETS:
        value, note, *interval = values[t.key]
        low, high = interval[0] if interval else (value, value)
        if t.limit is None:
            verdict = "NOT MEASURED" if "not measured" in note else "MEASURED"
        elif value is None:
            verdict = "NOT MEASURED"
        elif quick and not t.quick_valid:
            verdict = "N/A (quick)"
        elif low is not None and high is not None and low <= t.limit < high:
            verdict = "INCONCLUSIVE"   # the limit lies inside the measurement's quartiles
        else:
            met = value >= t.limit if t.higher_is_better else value <= t.limit
            verdict = "PASS" if met else "FAIL"
        out.append({"target": t.key, "description": t.text, "limit": t.limit, "unit": t.unit,
                    "higher_is_better": t.higher_is_better, "value": value, "verdict": verdict,
                    "note": note})
    return out


def _limit(t: dict) -> str:
    if t["limit"] is None:
        return ""
    sign = ">=" if t["higher_is_better"] else "<="
    return f"{sign} {t['limit']:g} {t['unit']}".strip()


def _kernel_lines(k: dict) -> list[str]:
    if not k or "error" in k:
        return [f"Kernel: {k.get('error', 'not run')}"]
    ref = k["reference"]
    lines = [f"Kernel: {k['controller']} on cases {', '.join(k['cases'])}, {k['steps_per_run']:,} "
             f"steps each, record=False; thread CPU, best of {k['rounds']} interleaved rounds; "
             f"ratios against {ref} of the same pass"]
    for name, ns in k["passes"].items():
        lines.append(f"  pass '{name}'")
        lines.append(f"    {'loop':<48} {'ns/step':>9} {'vs ' + ref:>14}")
        for row, value in ns.items():
            lines.append(f"    {row:<48} {value:>9.1f} {value / ns[ref]:>14.2f}")
    lines.append("  flag study (C with the measures): " + ", ".join(
        f"{flags} {v:.0f}" for flags, v in k["flag_study"].items()) + f" ns/step; kept {k['best_flags']}")
    lines.append("  back-to-back pairs (one run each, cases in turn), median [quartiles]:")
    for name, r in k["paired_ratios"].items():
        if "/" in name:
            lines.append(f"    {name:<46} ratio {r['median']:.2f} [{r['q1']:.2f}, {r['q3']:.2f}]")
    for name, d in k["paired_ns_per_step"].items():
        if "/" not in name:
            lines.append(f"    {name:<46} {d['median']:+.1f} ns/step [{d['q1']:+.1f}, {d['q3']:+.1f}]")
    a = k["agreement"]
    lines.append(f"  C reproduces the engine bit for bit (trajectory, torques, every measure) in "
                 f"{a['bitwise']}/{a['total']} runs of the study")
    return lines


def _lanes_lines(la: dict) -> list[str]:
    if not la or "error" in la:
        return [f"Batches: {la.get('error', 'not run')}"]
    lines = [f"Batches: robustness workload, {la['samples']} samples x {len(la['controllers'])} "
             f"controllers x {len(la['cases'])} cases = {la['runs']} runs of {la['duration_s']:g} s; "
             f"W = {la['width']}; one thread; best of {la['rounds']} rounds",
             f"  {'method':<24} {'ns per run-step':>16} {'steps/s per core':>17} {'vs C':>7}"]
    for name, v in la["steps_per_core_second"].items():
        lines.append(f"  {name:<24} {la['ns_per_run_step'][name]:>16.1f} {v:>17.3g} "
                     f"{la['vs_c'][name]:>7.2f}")
    for name, a in la["agreement"].items():
        worst = max(a["max_relative_difference"].values())
        lines.append(f"  {name}: {a['bitwise_equal']}/{a['runs']} runs bitwise, largest relative "
                     f"difference of a measure {worst:.2e}, diverged differently {a['diverged_differently']}")
    lines.append(f"  C: {la['c_command']}")
    return lines


def _whole_job_lines(wj: dict, hp: dict, gf: dict) -> list[str]:
    lines = []
    if wj and "error" not in wj:
        lines.append(f"Whole job: python -m sim.compare --no-plots (warm cache), best of "
                     f"{wj['rounds']} interleaved rounds with the C")
        for key in ("wall", "cpu"):
            b = wj[f"best_{key}_s"]
            lines.append(f"  {key:>4}: " + ", ".join(f"{d} {fmt(v, '.2f')} s" for d, v in b.items())
                         + f"; marginal {fmt(wj.get(f'marginal_{key}_ns_per_step'), '.0f')} ns/step "
                         f"(best rounds); per round "
                         + ", ".join(f"{v:.2f}" for v in wj.get(f"marginal_{key}_vs_c_rounds", []))
                         + "x the C")
        lines.append(f"  C over the nine runs {wj['c_ns_per_step']:.0f} ns/step with the trajectory kept "
                     f"({wj['c_measures_only_ns_per_step']:.0f} without); the engine in process "
                     f"{wj['engine_in_process_ns_per_step']:.0f} ns/step "
                     f"({wj['engine_in_process_ns_per_step'] / wj['c_ns_per_step']:.2f}x), "
                     f"{fmt(wj.get('engine_in_process_kept_ns_per_step'), '.0f')} with the "
                     "trajectory kept (thread CPU, per core)")
        if wj.get("thin_marginal_cpu_ns_per_step") is not None:
            lines.append(f"  with --save-every {wj['thin_save_every']}: cpu "
                         + ", ".join(f"{d} {fmt(v, '.2f')} s"
                                     for d, v in wj["thin_best_cpu_s"].items())
                         + f"; marginal {wj['thin_marginal_cpu_ns_per_step']:.0f} ns/step "
                         "(best rounds): the rest of the marginal is the trajectory files")
        fw = wj.get("file_work")
        if fw is not None and wj.get("c_with_files_ns_per_step") is not None:
            lines.append(f"  the long run's files ({fw['bytes'] / 1e6:.0f} MB), in this thread: "
                         f"write {fw['write_s']:.3f} s, CRC-32 {fw['crc32_s']:.3f} s, SHA-256 "
                         f"{fw['sha256_s']:.3f} s; the C with that work "
                         f"{wj['c_with_files_ns_per_step']:.0f} ns per extra step (23.2a+)")
        if wj["failed"]:
            lines.append(f"  FAILED runs: {wj['failed']}")
    elif wj:
        lines.append(f"Whole job: {wj['error']}")
    if hp and "error" not in hp:
        lines.append("Start-up: " + ", ".join(f"{name} best {v.get('best', math.nan):.3f} s "
                                             f"(median {v.get('median', math.nan):.3f})"
                                             for name, v in hp.items()))
    if gf and "error" not in gf:
        lines.append(f"Gravity floor: {gf['ns_per_sample']:.1f} ns per sample ({gf['cases']} cases "
                     f"x {gf['samples_per_case']:,} samples)"
                     + (f"; {gf['ns_per_sample_long']:.1f} ns over {gf['samples_per_case_long']:,}"
                        " samples per case" if "ns_per_sample_long" in gf else ""))
    return lines


def _figures_lines(wf: dict) -> list[str]:
    if not wf or "error" in wf:
        return [f"armctl compare with figures: {wf.get('error', 'not run')}"]
    lines = [f"armctl compare with figures, animation and report (whole processes; best of "
             f"{wf['rounds']} rounds where warm)" + (f", {' '.join(wf['arguments'])}"
                                                    if wf["arguments"] else "")]
    for name in (COLD, WARM_NEW, WARM_OWN, REPORT):
        r = wf.get(name, {})
        walls = ", ".join(fmt(w, ".2f") for w in r.get("walls", []))
        lines.append(f"  {name:<22} {_process(r)}" + (f"; rounds {walls} s" if walls else ""))
    if wf.get("failed"):
        lines.append(f"  FAILED: {wf['failed']}")
    return lines


def _long_lines(results: dict) -> list[str]:
    lines = []
    rob = results.get("robustness", {})
    if "runs" in rob:
        lines.append("sim.robustness" + (f" {' '.join(rob['arguments'])}" if rob["arguments"] else
                                         " (defaults)") + f"; warm-up {fmt(lookup(rob, 'warm_up', 'wall'), '.1f')} s")
        for mode, r in rob["runs"].items():
            lines.append(f"  {mode:<10} wall {fmt(r.get('wall'), '.1f')} s, CPU {fmt(r.get('cpu'), '.1f')} s,"
                         f" load average after {fmt(r.get('load_average_after'), '.1f')}"
                         + (f"  ERROR {r['error'][-300:]}" if r.get("error") else ""))
        lines.append(f"  results equal to --threads 2: {rob['bitwise_equal_to_threads_2']}")
        per = robustness_per_core(results)
        if per:
            lines.append(f"  per core: {per['cpu_ns']:.0f} ns of CPU per run-step over "
                         f"{per['runs']:,} runs ({per['run_steps']:.3g} run-steps) = "
                         f"{per['vs_c_per_core']:.2f}x the C's {per['c_ns']:.0f}; the lanes' kernel "
                         f"{fmt(per['lanes_ns'], '.0f')} ns, so "
                         f"{fmt(per['outside_kernel_ns'], '.0f')} ns per run-step go outside it")
    elif rob:
        lines.append(f"sim.robustness: {rob.get('error') or rob.get('skipped')}")
    tune = results.get("tune", {})
    if "run" in tune:
        r = tune["run"]
        lines.append("sim.tune" + (f" {' '.join(tune['arguments'])}" if tune["arguments"] else
                                   " (defaults)") + f": wall {fmt(r.get('wall'), '.1f')} s, CPU "
                     f"{fmt(r.get('cpu'), '.1f')} s, {r.get('evaluations')} candidates, load average "
                     f"after {fmt(r.get('load_average_after'), '.1f')}"
                     + (f"  ERROR {r['error'][-300:]}" if r.get("error") else ""))
    elif tune:
        lines.append(f"sim.tune: {tune.get('error') or tune.get('skipped')}")
    return lines


def _arms_lines(arms: dict) -> list[str]:
    if not arms or "error" in arms:
        return [f"Large arms: {arms.get('error', 'not run')}"]
    lines = [f"Large arms ({arms['status']}): ISMC, Case I, {arms['duration_s']:g} s"]
    for r in arms["rows"]:
        if "error" in r:
            lines.append(f"  {r['arm']:<8} ERROR {r['error']}")
        else:
            lines.append(f"  {r['arm']:<8} {r['joints']} joints, {r['step_instructions']} instructions: "
                         f"scalar {r['scalar_ns_per_step']:.0f} ns/step, lanes (W = {r.get('width')}) "
                         f"{fmt(r.get('lanes_ns_per_run_step'), '.0f')} ns per run-step")
    return lines


def _context_lines(ctx: dict, c_ns) -> list[str]:
    if not ctx or "error" in ctx:
        return [f"Context: {ctx.get('error', 'not run')}"]
    lines = ["Context (the nine runs, short horizons, trajectories only)"]
    for name, r in ctx.items():
        ratio = f"{r['ns_per_step'] / c_ns:,.0f}x the C" if c_ns else ""
        lines.append(f"  {name:<38} {r['ns_per_step']:>12,.0f} ns/step {ratio}; over "
                     f"{r['horizon_s']:g} s max |q - q_engine| = {r['max_abs_dq_rad']:.1e} rad "
                     f"({r['bitwise_runs']}/{r['runs']} bitwise)")
    return lines


def format_report(results: dict) -> str:
    """The full printed report: machine, targets, then every section's numbers."""
    mach = results.get("machine", {})
    lines = [f"{results.get('command', 'python -m bench')}  ({'QUICK smoke run' if results['options']['quick'] else 'full run'})",
             f"machine: {mach.get('cpu')}, {mach.get('cpu_count')} cores, load average "
             f"{mach.get('load_average')}; gcc {mach.get('gcc')}; casadi {mach.get('casadi')}",
             "Timing: interleaved rounds (best round) or back-to-back pairs (median, quartiles); "
             "in-process work in thread CPU time (per core), whole processes in wall time (per "
             "machine) with their CPU time, all threads and children (per core), beside.", "",
             "Targets (issues 14 and 23)"]
    for t in results.get("targets", []):
        lines.append(f"  {t['verdict']:<13} {t['target']:<3} {t['description']}: "
                     f"{fmt(t['value'], '.3g')} {t['unit'] if t['limit'] is not None else ''} "
                     f"(target {_limit(t)}) {t['note']}".rstrip())
    lines += [""] + _kernel_lines(results.get("kernel", {}))
    lines += [""] + _whole_job_lines(results.get("whole_job", {}), results.get("help", {}),
                                     results.get("gravity_floor", {}))
    lines += [""] + _figures_lines(results.get("with_figures", {}))
    lines += [""] + _lanes_lines(results.get("lanes", {}))
    lines += [""] + _arms_lines(results.get("large_arms", {}))
    lines += [""] + _context_lines(results.get("context", {}), lookup(results, "whole_job", "c_ns_per_step"))
    lines += [""] + _long_lines(results)
    bt = results.get("batch_threads", {})
    if "bitwise_equal" in bt:
        lines.append(f"run_batch threads 1 vs 2 ({bt['runs']} OISMC runs with runtime gains): "
                     f"{'equal' if bt['bitwise_equal'] else 'DIFFERENT'}")
    return "\n".join(lines)


def write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically, with the mode the umask gives a new file."""
    from sim.core.outputs import atomic_write

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(Path(path), lambda handle: handle.write(text.encode()))


def write_json(results: dict, path: Path) -> None:
    """Strict JSON, written atomically (:func:`sim.core.outputs.write_json`)."""
    from sim.core.outputs import write_json as write

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write(Path(path), results)

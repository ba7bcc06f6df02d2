"""The whole job a user pays for (issue 14, target 1).

- ``python -m sim.compare --no-plots`` as a whole process at 40 s and at 10 s: the
  difference per simulated step (nine runs of 300,000 more steps each) against the
  hand-written C per step over the same nine runs, in the same rounds (keeping the
  trajectory, as the study does and as the issue's C loop did; without it, beside): each
  round's marginal cost against that round's C, median over the rounds; and the same pair
  with ``--save-every 100`` (trajectory files a hundredth the size, the measures still over
  every step), which splits the marginal cost into the files and the rest;
- the warm 10 s study as a whole process, and ``python -m sim.compare --help`` beside a bare
  ``python -c pass``;
- the gravity floor (:func:`sim.studies.common.gravity_floor.gravity_reference_eci`) per sample.

Processes get a warm engine cache of their own (``ARMCTL_CACHE``), filled by one short
study first, and a fresh ``--out`` folder each. Wall times are the issue's measure; the
processes' CPU times (user + system, all threads, ``RUSAGE_CHILDREN``) are reported beside
them: ``sim.compare`` runs the cases of a controller on two threads, so its wall time is per
machine and its CPU time per core, which is what the single-thread C is held against (issue
23). The engine in this process, with and without the trajectory kept, splits the process's
cost per step into the loop and the rest. It is the study's loop (regrouped on this arm,
:func:`sim.engine.graph.default_regroup`); the C is the loop as derived
(:mod:`bench.baselines.c_loop`).
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from bench.baselines.c_loop import STUDY, CLoop, gain_vector
from bench.study import Study
from bench.timing import Repeats, interleaved, quartiles, time_process

__all__ = ["compare_command", "whole_job_benchmark", "file_work", "help_benchmark",
           "gravity_floor_benchmark", "BARE", "NUMPY_IMPORT", "HELP"]

BARE, NUMPY_IMPORT, HELP = ("python -c pass", "python -c 'import numpy'",
                            "python -m sim.compare --help")


#: ``--save-every`` of the thin pair: the files keep one sample in this many.
THIN = 100


def compare_command(out: Path, duration: float | None = None, save_every: int = 1) -> list[str]:
    cmd = [sys.executable, "-m", "sim.compare", "--no-plots", "--quiet", "--out", str(out)]
    if save_every != 1:
        cmd += ["--save-every", str(save_every)]
    return cmd + ([] if duration is None else ["--duration", repr(float(duration))])


def _best(results: list[dict], key: str) -> float | None:
    values = [r[key] for r in results if r.get("returncode") == 0 and r.get(key) is not None]
    return min(values) if values else None


def _out(work: Path, k: int, written: list) -> Path:
    written.append(work / f"run{k}")
    return written[-1]


def _trajectory_bytes(folder: Path) -> int | None:
    files = list((folder / "trajectories").glob("*.npz"))
    return sum(f.stat().st_size for f in files) if files else None


def file_work(folder: Path, rounds: int = 3) -> dict | None:
    """What the files of a study cost any program that writes them, timed on the bytes of
    ``folder``'s trajectory files in this thread (CPU, best of ``rounds``): writing them to
    new files (the kernel's copy into its page cache, ``write(2)`` as from C), their zip
    members' CRC-32 (zlib) and the output marker's SHA-256 of every file (OpenSSL), in
    seconds; the libraries and system calls a hand-written C would use for the same files."""
    import hashlib
    import zlib

    files = sorted((folder / "trajectories").glob("*.npz"))
    if not files:
        return None
    data = [f.read_bytes() for f in files]
    target = Path(tempfile.mkdtemp(prefix="armctl-bench-files-", dir=folder))

    def write():
        for k, blob in enumerate(data):
            with open(target / f"{k}.npz", "wb") as handle:
                handle.write(blob)

    jobs = {"write": write, "crc32": lambda: [zlib.crc32(blob) for blob in data],
            "sha256": lambda: [hashlib.sha256(blob).digest() for blob in data]}
    timed = interleaved(jobs, rounds)
    return {"bytes": sum(len(b) for b in data),
            **{f"{name}_s": t["cpu"].best for name, t in timed.items()}}


def whole_job_benchmark(study: Study, durations: tuple[float, float], rounds: int, cache: Path,
                        flags=("-O3",), dt: float = 1e-4, work: Path | None = None) -> dict:
    """``sim.compare`` at the short and the long horizon, and the C over the study's nine
    runs at the short one, interleaved; the marginal cost per step of the long one."""
    from sim.engine.settings import SimulationSettings
    from sim.engine.simulator import Simulator

    short, long_ = durations
    env = {"ARMCTL_CACHE": str(cache)}
    work = Path(tempfile.mkdtemp(prefix="armctl-bench-compare-", dir=work))
    warm = time_process(compare_command(work / "warm-up", 0.01), env)
    settings = SimulationSettings(dt=dt, duration=short)
    sims = {name: Simulator(study.model, ctl, settings, cache=cache, regroup=False)
            for name, ctl in study.controllers.items()}     # the C's loop, as derived
    engines = {name: Simulator(study.model, ctl, settings, cache=cache)
               for name, ctl in study.controllers.items()}  # sim.compare's, the default
    jobs = [(study.laws[r.controller], sims[r.controller],
             sims[r.controller].prepare(r.x0, r.r)) for r in study.runs]
    gains = {name: gain_vector(law) for name, law in study.laws.items()}
    counter, written = iter(range(10 ** 6)), []
    loop = CLoop(flags, STUDY)
    try:
        tasks = {
            f"compare {short:g} s": lambda: time_process(
                compare_command(work / f"run{next(counter)}", short), env),
            f"compare {long_:g} s": lambda: time_process(
                compare_command(_out(work, next(counter), written), long_), env),
            f"compare {short:g} s, thin": lambda: time_process(
                compare_command(work / f"run{next(counter)}", short, THIN), env),
            f"compare {long_:g} s, thin": lambda: time_process(
                compare_command(work / f"run{next(counter)}", long_, THIN), env),
            "C, nine runs": lambda: [loop.run_like(law, sim, i, gains=gains[law.name])
                                     for law, sim, i in jobs],
            "C, nine runs, trajectory kept": lambda: [
                loop.run_like(law, sim, i, gains=gains[law.name], record=True)
                for law, sim, i in jobs],
            "engine in process, nine runs": lambda: [engines[law.name].run(i, record=False)
                                                     for law, _, i in jobs],
            "engine in process, nine runs, trajectory kept": lambda: [
                engines[law.name].run(i, record=True) for law, _, i in jobs],
        }
        timed = interleaved(tasks, rounds, keep=True)
    finally:
        loop.close()
    short_runs, long_runs = timed[f"compare {short:g} s"]["results"], timed[f"compare {long_:g} s"]["results"]
    steps = (int(round(long_ / dt)) - int(round(short / dt))) * len(study.runs)
    def per_step(name):
        return timed[name]["cpu"].best / (len(study.runs) * settings.steps) * 1e9

    c_ns, eng_ns = per_step("C, nine runs, trajectory kept"), per_step("engine in process, nine runs")
    out = {"durations_s": [short, long_], "rounds": rounds, "warm_up": warm,
           "processes": {f"{short:g} s": short_runs, f"{long_:g} s": long_runs},
           "c_command": loop.command, "c_ns_per_step": c_ns, "engine_in_process_ns_per_step": eng_ns,
           "c_measures_only_ns_per_step": per_step("C, nine runs"),
           "engine_in_process_kept_ns_per_step": per_step(
               "engine in process, nine runs, trajectory kept"),
           "c_times": timed["C, nine runs, trajectory kept"]["cpu"].as_dict(),
           "engine_times": timed["engine in process, nine runs"]["cpu"].as_dict(),
           "thin_save_every": THIN,
           "long_trajectory_bytes": _trajectory_bytes(written[-1]) if written else None,
           "failed": [r.get("error", "") for r in short_runs + long_runs if r.get("returncode") != 0]}
    c_rounds = timed["C, nine runs, trajectory kept"]["cpu"].seconds
    for key in ("wall", "cpu"):
        a, b = _best(short_runs, key), _best(long_runs, key)
        out[f"best_{key}_s"] = {f"{short:g} s": a, f"{long_:g} s": b}
        if a is not None and b is not None:
            out[f"marginal_{key}_ns_per_step"] = (b - a) / steps * 1e9
            out[f"marginal_{key}_vs_c_best_rounds"] = out[f"marginal_{key}_ns_per_step"] / c_ns
        # each round's own ratio: its marginal cost against its own C
        per_round = [((lr[key] - sr[key]) / steps) / (c / (len(study.runs) * settings.steps))
                     for sr, lr, c in zip(short_runs, long_runs, c_rounds)
                     if sr.get("returncode") == 0 and lr.get("returncode") == 0]
        if per_round:
            out[f"marginal_{key}_vs_c_rounds"] = per_round
            out[f"marginal_{key}_vs_c"] = quartiles(per_round)["median"]
            out[f"marginal_{key}_vs_c_quartiles"] = [quartiles(per_round)["q1"],
                                                    quartiles(per_round)["q3"]]
    work_s = file_work(written[-1]) if written else None
    if work_s is not None:
        out["file_work"] = work_s
        # the C doing the same work: its loop, plus the same files' bytes written, checksummed
        # and hashed, per extra step (the files of the long run less those of the short one)
        extra = work_s["write_s"] + work_s["crc32_s"] + work_s["sha256_s"]
        files_ns = extra * (1 - short / long_) / steps * 1e9
        out["c_with_files_ns_per_step"] = c_ns + files_ns
        # each round's marginal CPU against that round's C with the same file work added
        per_round = [((lr["cpu"] - sr["cpu"]) / steps * 1e9)
                     / (c / (len(study.runs) * settings.steps) * 1e9 + files_ns)
                     for sr, lr, c in zip(short_runs, long_runs, c_rounds)
                     if sr.get("returncode") == 0 and lr.get("returncode") == 0]
        if per_round:
            q = quartiles(per_round)
            out["marginal_cpu_vs_c_with_files_rounds"] = per_round
            out["marginal_cpu_vs_c_with_files"] = q["median"]
            out["marginal_cpu_vs_c_with_files_quartiles"] = [q["q1"], q["q3"]]
    thin = [timed[f"compare {d:g} s, thin"]["results"] for d in (short, long_)]
    a, b = _best(thin[0], "cpu"), _best(thin[1], "cpu")
    out["thin_best_cpu_s"] = {f"{short:g} s": a, f"{long_:g} s": b}
    if a is not None and b is not None:
        out["thin_marginal_cpu_ns_per_step"] = (b - a) / steps * 1e9
    out["failed"] += [r.get("error", "") for r in thin[0] + thin[1] if r.get("returncode") != 0]
    return out


def help_benchmark(rounds: int) -> dict:
    """``python -m sim.compare --help`` against ``python -c pass`` and ``import numpy``,
    whole processes."""
    commands = {BARE: [sys.executable, "-c", "pass"],
                NUMPY_IMPORT: [sys.executable, "-c", "import numpy"],
                HELP: [sys.executable, "-m", "sim.compare", "--help"]}
    timed = interleaved({name: (lambda cmd=cmd: time_process(cmd)) for name, cmd in commands.items()},
                        rounds, keep=True)
    out = {}
    for name, t in timed.items():
        wall = Repeats([r["wall"] for r in t["results"] if r["returncode"] == 0])
        out[name] = wall.as_dict() if wall.seconds else {"error": t["last"].get("error")}
    return out


def gravity_floor_benchmark(study: Study, duration: float, rounds: int, dt: float = 1e-4,
                            longer: float = 10.0) -> dict:
    """ns per sample of the gravity floor over the study's cases (compiled reduction, warm),
    at ``duration`` and at ``longer`` times it (what a call costs besides its samples)."""
    from sim.engine.settings import SimulationSettings
    from sim.studies.common.gravity_floor import gravity_reference_eci

    cases = list(study.scenarios.values())
    out = {}
    for label, horizon in (("", duration), ("_long", duration * longer)):
        settings = SimulationSettings(dt=dt, duration=horizon)

        def floors(settings=settings):
            return [gravity_reference_eci(study.model, sc, settings) for sc in cases]

        floors()  # compile or load the reduction
        timed = interleaved({"gravity floor": floors}, rounds)["gravity floor"]
        out.update({f"samples_per_case{label}": settings.steps,
                    f"times{label}": timed["cpu"].as_dict(),
                    f"ns_per_sample{label}": timed["cpu"].best / (len(cases) * settings.steps)
                    * 1e9})
    return {"cases": len(cases), **out}

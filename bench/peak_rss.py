"""Peak resident memory of one engine run, measured in a fresh interpreter.

``python -m bench.peak_rss --cache DIR`` sets up one Simulator (from the
cache), reads the process's resident set (``VmRSS``, ``VmHWM`` from
``/proc/self/status`` and ``ru_maxrss``), resets the high-water mark (writing
5 to ``/proc/self/clear_refs``), runs one simulation, reads them again and
prints one JSON object. :func:`measure` starts that child and returns its
numbers, next to the sizes of the arrays the run returns and of the compiled
function's work vector.

``VmHWM`` is the number to read: on Linux, ``ru_maxrss`` of a child started
by ``fork``/``vfork`` + ``exec`` keeps the high-water mark of the parent's
memory at the time of the exec, so it can exceed anything the child used.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys

__all__ = ["measure", "main"]


def _status_kb(field: str) -> int | None:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def _memory_mb() -> dict:
    # Linux reports ru_maxrss and /proc/self/status in KiB
    return {"vm_rss_mb": (_status_kb("VmRSS") or 0) / 1024,
            "vm_hwm_mb": (_status_kb("VmHWM") or 0) / 1024,
            "ru_maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def _reset_peak() -> bool:
    """Reset VmHWM to the current RSS (Linux >= 4.0); False if not possible."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def main(argv=None) -> int:
    """Child entry point: one run, peak RSS before and after, JSON on stdout."""
    parser = argparse.ArgumentParser(prog="python -m bench.peak_rss", description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--dt", type=float, default=1e-4)
    parser.add_argument("--controller", default="ismc")
    parser.add_argument("--case", default="I")
    parser.add_argument("--cache", default=None)
    args = parser.parse_args(argv)

    from sim.engine.settings import SimulationSettings
    from sim.model import load_model
    from sim.scenarios import paper_cases
    from sim.engine.simulator import Simulator
    from sim.study.runner import design_controller
    from sim.study.variants import resolve_variant

    model = load_model("arm2")
    variant = resolve_variant("paper")
    ctl = design_controller(args.controller, model, variant)
    settings = SimulationSettings(dt=args.dt, duration=args.duration)
    sim = Simulator(model, ctl, settings, cache=args.cache)
    scenario = paper_cases(model.n, sine_start=variant.sine_start)[args.case]
    before = _memory_mb()
    reset = _reset_peak()
    traj = sim.simulate(scenario.x0, scenario.reference_vector())
    after = _memory_mb()
    N, nz = settings.steps, 1 + traj.x.shape[1] + traj.xi.shape[1]
    print(json.dumps({
        "controller": args.controller, "case": args.case, "duration_s": args.duration,
        "steps": N, "backend": sim.backend, "before": before, "after": after,
        "peak_reset": reset, "peak_during_run_mb": after["vm_hwm_mb"],
        "increase_mb": after["vm_hwm_mb"] - before["vm_rss_mb"] if reset
        else after["vm_hwm_mb"] - before["vm_hwm_mb"],
        "x_u_arrays_mb": (traj.x.nbytes + traj.u.nbytes) / 2**20,
        "output_arrays_mb": ((N + 1) * nz + N * traj.u.shape[1]) * 8 / 2**20,
        "work_vector_mb": sim.function.sz_w() * 8 / 2**20,
    }))
    return 0


def measure(cache, duration: float = 10.0, dt: float = 1e-4, timeout: float = 600) -> dict:
    """Run the child in a fresh interpreter (CWD and environment inherited) and parse it."""
    cmd = [sys.executable, "-m", "bench.peak_rss", "--cache", str(cache),
           "--duration", repr(duration), "--dt", repr(dt)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "ARMCTL_CACHE": str(cache)})
    if proc.returncode != 0:
        return {"error": proc.stderr.strip()[-2000:], "command": " ".join(cmd)}
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    result["command"] = " ".join(cmd[1:])
    return result


if __name__ == "__main__":
    raise SystemExit(main())

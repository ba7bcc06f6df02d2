"""How a benchmark entry publishes its run: the report printed, the numbers and the report
written beside each other (``NAME.json``, ``NAME.txt``), atomically."""
from __future__ import annotations

from pathlib import Path

__all__ = ["publish"]


def publish(out: Path, results: dict, report: str) -> int:
    """Print ``report``, write ``results`` to ``out`` (strict JSON) and ``report`` to ``out``
    with the suffix ``.txt``; ``results["wall_s"]`` (s) is the run's wall time. Returns 0,
    the entry's exit status."""
    from sim.core.outputs import atomic_write, write_json

    print(report)
    write_json(out, results)
    atomic_write(out.with_suffix(".txt"), lambda fh: fh.write((report + "\n").encode()))
    print(f"\n{results['wall_s']:.0f} s; results written to {out}")
    return 0

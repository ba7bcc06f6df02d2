"""How a benchmark entry publishes its run: the report printed, the numbers and the report
written beside each other (``NAME.json``, ``NAME.txt``), atomically."""
from __future__ import annotations

import argparse
import os
from pathlib import Path

__all__ = ["publish", "results_path"]


def results_path(text: str) -> Path:
    """``--out``'s type (argparse): a file name whose folder exists or can be made and is
    writable, checked before the run; a folder, or a folder in the way, is refused (exit 2,
    one line naming the flag)."""
    path = Path(text)
    if not text:
        raise argparse.ArgumentTypeError("an empty name; give a results file name (such as "
                                         "results.json)")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder, not a results file name "
                                         "(such as results.json)")
    folder = path.parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot write {text!r}: {folder} is not a writable "
                                         "folder")
    return path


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

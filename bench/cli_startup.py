"""``python -m bench.cli_startup``: wall time of ``armctl --help`` against a bare interpreter.

Whole processes, interleaved (interpreter, ``armctl --help``, ``armctl compare --help``,
``import numpy, casadi``) so that a slow moment of the shared machine affects every
command alike; best and median of the repeats. Target: ``armctl --help`` <= 0.5 s.
Writes ``bench/cli_startup.json``.
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

from bench.timing import Repeats, Stopwatch, machine_info

__all__ = ["main"]

OUT = Path(__file__).resolve().parent / "cli_startup.json"
TARGET_S = 0.5


def _commands() -> dict[str, list[str]]:
    armctl = shutil.which("armctl", path=str(Path(sys.executable).parent)) or "armctl"
    return {"python -c pass": [sys.executable, "-c", "pass"],
            "armctl --help": [armctl, "--help"],
            "armctl compare --help": [armctl, "compare", "--help"],
            "python -c 'import numpy, casadi'": [sys.executable, "-c", "import numpy, casadi"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.cli_startup", description=__doc__)
    parser.add_argument("--repeats", type=int, default=20, help="runs of each command (default 20)")
    parser.add_argument("--out", type=Path, default=OUT, help=f"results file (default {OUT})")
    args = parser.parse_args(argv)
    commands = _commands()
    times = {name: Repeats() for name in commands}
    for _ in range(args.repeats):
        for name, cmd in commands.items():
            with Stopwatch() as sw:
                subprocess.run(cmd, check=True, capture_output=True)
            times[name].add(sw.seconds)
    base = times["python -c pass"].best
    rows = {name: {**t.as_dict(), "vs_interpreter": t.best / base} for name, t in times.items()}
    for name, row in rows.items():
        print(f"{name:34s} best {row['best']:.3f} s  median {row['median']:.3f} s  "
              f"{row['vs_interpreter']:.2f} x the bare interpreter")
    best = rows["armctl --help"]["best"]
    print(f"armctl --help: {best:.3f} s (target <= {TARGET_S} s: {'met' if best <= TARGET_S else 'MISSED'})")
    args.out.write_text(json.dumps({"rows": rows, "target_s": TARGET_S, "machine": machine_info(),
                                    "command": "python -m bench.cli_startup"}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

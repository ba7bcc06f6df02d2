"""``python -m bench``: time the engine against the baselines and write results.json."""
from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

__all__ = ["main"]

DEFAULT_OUT = Path(__file__).resolve().parent / "results.json"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m bench",
        description="Time the armctl engine on the paper's nine-run study (3 controllers x "
                    "3 cases, dt = 0.1 ms, 10 s) against a hand-written C loop, a NumPy "
                    "loop, SciPy solve_ivp and python-control; check that every baseline "
                    "reproduces the engine's trajectory.")
    parser.add_argument("--quick", action="store_true",
                        help="smoke run: 1 s study, short baselines, 100 batch runs")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"where to write the results (default {DEFAULT_OUT})")
    parser.add_argument("--skip-slow", action="store_true",
                        help="skip the SciPy and python-control baselines")
    parser.add_argument("--skip-compare", action="store_true",
                        help="do not time python -m sim.compare as a subprocess")
    return parser


def main(argv=None) -> int:
    """Run the benchmark; prints the report, writes ``--out``; returns 0."""
    args = _parser().parse_args(argv)
    from bench.report import add_ratios, evaluate_targets, format_report, write_json
    from bench.runner import options_for, run_benchmark
    from bench.timing import Stopwatch, machine_info

    opts = options_for(args.quick, args.skip_slow, compare=not args.skip_compare)
    with Stopwatch() as total:
        results = run_benchmark(opts)
    add_ratios(results)
    results["targets"] = evaluate_targets(results)
    results["machine"] = machine_info()
    argv_used = sys.argv[1:] if argv is None else list(argv)
    results["command"] = "python -m bench" + "".join(" " + shlex.quote(a) for a in argv_used)
    results["benchmark_wall_s"] = total.seconds
    print(format_report(results))
    print(f"\nbenchmark wall time {total.seconds:.1f} s; results written to {args.out}")
    write_json(results, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

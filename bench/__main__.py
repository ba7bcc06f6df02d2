"""``python -m bench``: measure every target of issue 14, write results and docs/performance.md."""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

__all__ = ["main"]

HERE = Path(__file__).resolve().parent
QUICK_DIR = HERE / "quick"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m bench",
        description="Measure the armctl engine against issue 14's targets: the whole job "
                    "(sim.compare at 40 s minus 10 s) and the kernel against the best "
                    "hand-written scalar C, the measures' and the gravity floor's cost per "
                    "sample, start-up, batches in SIMD lanes against scalar C, sim.robustness "
                    "and sim.tune at their defaults (and with other threads and a Dask "
                    "scheduler), large arms. Prints PASS/FAIL per target, writes "
                    "bench/results.json, bench/last_run.txt and the generated section of "
                    "docs/performance.md.")
    parser.add_argument("--quick", action="store_true",
                        help="smoke run of every section on short horizons (about 2 minutes); "
                             "writes to bench/quick/ and leaves docs/performance.md alone")
    parser.add_argument("--skip-long", action="store_true",
                        help="leave out the sim.robustness and sim.tune runs")
    parser.add_argument("--arm", action="append", default=[], metavar="FOLDER",
                        help="a generated model folder to add to the large-arms table (repeatable)")
    parser.add_argument("--out", type=Path, default=None,
                        help="folder for results.json and last_run.txt (default bench/, or "
                             "bench/quick/ with --quick)")
    parser.add_argument("--no-page", "--no-readme", dest="no_page", action="store_true",
                        help="do not rewrite docs/performance.md (--no-readme: its older name)")
    return parser


def main(argv=None) -> int:
    """Run the benchmark; prints the report, writes the results; returns 0."""
    args = _parser().parse_args(argv)
    for folder in args.arm:
        if not (Path(folder) / "manifest.json").is_file():
            _parser().error(f"argument --arm: {folder} is not a generated model folder "
                            "(no manifest.json)")
    from bench.performance_page import update_page
    from bench.report import evaluate_targets, format_report, write_json, write_text
    from bench.runner import options_for, run_benchmark
    from bench.timing import machine_info

    out = args.out or (QUICK_DIR if args.quick else HERE)
    opts = options_for(args.quick, long=not args.skip_long, arms=args.arm)
    start = time.perf_counter()
    results = run_benchmark(opts)
    results["benchmark_wall_s"] = time.perf_counter() - start
    results["machine"] = machine_info()
    used = sys.argv[1:] if argv is None else list(argv)
    results["command"] = "python -m bench" + "".join(" " + shlex.quote(a) for a in used)
    results["finished"] = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    results["targets"] = evaluate_targets(results)
    report = format_report(results)
    print(report)
    write_json(results, out / "results.json")
    write_text(out / "last_run.txt", report + "\n")
    written = [str(out / "results.json"), str(out / "last_run.txt")]
    if not (args.quick or args.no_page or args.out):
        update_page(results)
        written.append("docs/performance.md (its generated section)")
    print(f"\nbenchmark wall time {results['benchmark_wall_s']:.0f} s; wrote {', '.join(written)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

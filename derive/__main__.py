"""``python -m derive``: derive an n-link arm and write ``generated/arm<n>/``."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from derive.arm import DEFAULT_PARAMETERS, Q1_ZEROS
from derive.codegen import write_model

REPO = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m derive",
        description="Derive a planar arm's equations of motion with SymPy and generate "
                    "CasADi functions, C source and a manifest.")
    parser.add_argument("--links", type=int, default=2, choices=sorted(DEFAULT_PARAMETERS),
                        help="number of links (default 2, the paper's arm)")
    parser.add_argument("--q1-zero", default="horizontal", choices=list(Q1_ZEROS),
                        help="where q1 = 0 points: horizontal (Appendix I, default), hanging "
                             "or upright vertical")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default generated/arm<links>, with _<q1-zero> "
                             "unless horizontal)")
    args = parser.parse_args(argv)
    suffix = "" if args.q1_zero == "horizontal" else f"_{args.q1_zero}"
    out = args.out if args.out is not None else REPO / "generated" / f"arm{args.links}{suffix}"
    start = time.perf_counter()
    manifest = write_model(args.links, out, args.q1_zero)
    elapsed = time.perf_counter() - start
    count = len(manifest["functions"])
    print(f"derived {manifest['model']}: {count} functions into {out} in {elapsed:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

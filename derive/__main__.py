"""``python -m derive``: derive an n-link arm and write ``generated/arm<n>/``."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from derive.arm import DEFAULT_PARAMETERS
from derive.codegen import STAGES, write_model

REPO = Path(__file__).resolve().parent.parent


def checkout_models() -> Path | None:
    """The source checkout's ``generated/``, or None when derive runs from an installed
    package (whose models are read-only package data)."""
    return REPO / "generated" if (REPO / "pyproject.toml").is_file() and (REPO / "generated").is_dir() else None


def _stage_bar(quiet: bool):
    """``(report, close)``: a tqdm bar over :data:`STAGES` on stderr, silent off a terminal."""
    from tqdm import tqdm

    bar = tqdm(total=len(STAGES), unit="stage", file=sys.stderr, leave=False,
               disable=quiet or not sys.stderr.isatty())

    def report(stage: str) -> None:  # a stage has begun: the ones before it are done
        if stage in STAGES:
            bar.update(STAGES.index(stage) - bar.n)
        bar.set_description_str(stage)
    return report, bar.close


def main(argv=None, prog: str = "python -m derive") -> int:
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Derive a planar arm's equations of motion with SymPy and generate "
                    "CasADi functions, C source and a manifest.")
    parser.add_argument("--links", type=int, default=2, choices=sorted(DEFAULT_PARAMETERS),
                        help="number of links (default 2, the paper's arm)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default in a source checkout: generated/arm<links>; "
                             "required for an installed armctl)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    models = checkout_models()
    if args.out is None and models is None:
        parser.error("argument --out: required outside a source checkout (the installed models "
                     "are read-only), e.g. --out models/arm%d" % args.links)
    out = args.out if args.out is not None else models / f"arm{args.links}"
    start = time.perf_counter()
    report, close = _stage_bar(args.quiet)
    try:
        manifest = write_model(args.links, out, progress=report)
    finally:
        close()
    elapsed = time.perf_counter() - start
    count = len(manifest["functions"])
    print(f"derived {manifest['model']}: {count} functions into {out} in {elapsed:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

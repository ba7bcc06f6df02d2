"""``python -m derive``: derive an arm and write ``generated/<name>/``.

``--links N`` derives the planar arm of N uniform rods (``generated/arm<N>``);
``--urdf FILE`` derives the serial chain of a URDF (``generated/<NAME>``, NAME
defaulting to the URDF's robot name). Bad input exits with status 2 and one line.
"""
from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from derive.arm import DEFAULT_PARAMETERS

REPO = Path(__file__).resolve().parent.parent
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m derive",
        description="Derive an arm's equations of motion with SymPy and generate CasADi "
                    "functions, C source and a manifest: a planar arm of uniform rods "
                    "(--links) or any serial chain of a URDF (--urdf).")
    parser.add_argument("--links", type=int, default=None, choices=sorted(DEFAULT_PARAMETERS),
                        help="number of links of the planar arm (default 2, the paper's arm)")
    parser.add_argument("--urdf", type=Path, default=None, metavar="FILE",
                        help="derive the serial chain of this URDF instead")
    parser.add_argument("--base", default=None, metavar="LINK",
                        help="with --urdf: first link of the chain (default the root link)")
    parser.add_argument("--tip", default=None, metavar="LINK",
                        help="with --urdf: last link of the chain (default the only leaf)")
    parser.add_argument("--name", default=None,
                        help="with --urdf: model name (default the URDF's robot name)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default generated/<name>)")
    return parser


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.urdf is None:
        for flag in ("base", "tip", "name"):
            if getattr(args, flag) is not None:
                parser.error(f"argument --{flag}: only with --urdf")
        return _planar(args.links if args.links is not None else 2, args.out)
    if args.links is not None:
        parser.error("argument --links: not with --urdf")
    if args.name is not None and not NAME.fullmatch(args.name):
        parser.error(f"argument --name: {args.name!r} must be letters, digits, '_', '.' "
                     "or '-', starting with a letter or digit")
    return _urdf(args)


def _planar(links: int, out: Path | None) -> int:
    from derive.artifacts import OutputFolderError
    from derive.codegen import write_model

    out = out if out is not None else REPO / "generated" / f"arm{links}"
    start = time.perf_counter()
    try:
        manifest = write_model(links, out)
    except OutputFolderError as err:
        print(f"python -m derive: error: {err}", file=sys.stderr)
        return 2
    _report(manifest, out, time.perf_counter() - start)
    return 0


def _urdf(args) -> int:
    from derive.artifacts import OutputFolderError
    from derive.serial_codegen import write_urdf_model
    from derive.urdf import UrdfError, read_urdf

    start = time.perf_counter()
    try:
        name = args.name
        if name is None and args.out is None:
            name = read_urdf(args.urdf).name
            if not NAME.fullmatch(name):
                raise UrdfError(f"{args.urdf}: robot name {name!r} is not a folder name; "
                                "give --name")
        out = args.out if args.out is not None else REPO / "generated" / name
        manifest = write_urdf_model(args.urdf, out, base=args.base, tip=args.tip)
    except (UrdfError, OutputFolderError) as err:
        print(f"python -m derive: error: {err}", file=sys.stderr)
        return 2
    _report(manifest, out, time.perf_counter() - start)
    return 0


def _report(manifest: dict, out: Path, elapsed: float) -> None:
    count = len(manifest["functions"])
    print(f"derived {manifest['model']}: {manifest['links']} joints, {count} functions into "
          f"{out} in {elapsed:.2f} s")


if __name__ == "__main__":
    sys.exit(main())

"""``python -m derive``: derive an arm and write its generated model folder.

``--links N`` derives the planar arm of N uniform rods (``generated/arm<N>``);
``--urdf FILE`` derives the serial chain of a URDF (``generated/<NAME>``, NAME
defaulting to the URDF's robot name). In a source checkout the default folder is its
``generated/``; an installed armctl needs ``--out`` (its models are read-only package
data). Bad input exits with status 2 and one line.
"""
from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from derive.planar.arm import DEFAULT_PARAMETERS, Q1_ZEROS

REPO = Path(__file__).resolve().parent.parent
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
NAME_MAX = 128  # characters of a model name


class _Parser(argparse.ArgumentParser):
    """Errors are one line (``prog: error: ...``, exit 2)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser(prog: str) -> argparse.ArgumentParser:
    parser = _Parser(
        prog=prog,
        description="Derive an arm's equations of motion with SymPy and generate CasADi "
                    "functions, C source and a manifest: a planar arm of uniform rods "
                    "(--links) or any serial chain of a URDF (--urdf).")
    parser.add_argument("--links", type=int, default=None, choices=sorted(DEFAULT_PARAMETERS),
                        help="number of links of the planar arm (default 2, the paper's arm)")
    parser.add_argument("--q1-zero", default=None, choices=list(Q1_ZEROS),
                        help="planar arm: where q1 = 0 points: horizontal (Appendix I, default), "
                             "hanging or upright vertical; the default folder gets _<q1-zero> "
                             "unless horizontal")
    parser.add_argument("--urdf", type=Path, default=None, metavar="FILE",
                        help="derive the serial chain of this URDF instead")
    parser.add_argument("--base", default=None, metavar="LINK",
                        help="with --urdf: first link of the chain (default the root link)")
    parser.add_argument("--tip", default=None, metavar="LINK",
                        help="with --urdf: last link of the chain (default the only leaf)")
    parser.add_argument("--name", default=None,
                        help="with --urdf: model name (default the URDF's robot name, or the "
                             "--out folder's name)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder (default in a source checkout: generated/<name>; "
                             "required for an installed armctl)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    return parser


def checkout_models() -> Path | None:
    """The source checkout's ``generated/``, or None when derive runs from an installed
    package (whose models are read-only package data)."""
    root = REPO / "generated"
    return root if (REPO / "pyproject.toml").is_file() and root.is_dir() else None


def _stage_bar(quiet: bool):
    """``(report, close)``: a tqdm bar over the stages of ``derive.codegen.planar.STAGES`` on
    stderr, silent off a terminal."""
    from tqdm import tqdm

    from derive.codegen.planar import STAGES

    bar = tqdm(total=len(STAGES), unit="stage", file=sys.stderr, leave=False,
               disable=quiet or not sys.stderr.isatty())

    def report(stage: str) -> None:  # a stage has begun: the ones before it are done
        if stage in STAGES:
            bar.update(STAGES.index(stage) - bar.n)
        bar.set_description_str(stage)
    return report, bar.close


def main(argv=None, prog: str = "python -m derive") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    if args.urdf is None:
        for flag in ("base", "tip", "name"):
            if getattr(args, flag) is not None:
                parser.error(f"argument --{flag}: only with --urdf")
    else:
        for flag in ("links", "q1_zero"):
            if getattr(args, flag) is not None:
                parser.error(f"argument --{flag.replace('_', '-')}: not with --urdf")
    if args.name is not None and not NAME.fullmatch(args.name):
        parser.error(f"argument --name: {args.name!r} must be letters, digits, '_', '.' "
                     "or '-', starting with a letter or digit")
    if args.name is not None and len(args.name) > NAME_MAX:
        parser.error(f"argument --name: {len(args.name)} characters; at most {NAME_MAX} (it "
                     "names the model's folder and C file)")
    models = checkout_models()
    if args.out is None and models is None:
        parser.error("argument --out: required outside a source checkout (the installed models "
                     "are read-only), e.g. --out models/arm2")
    from armctl.base.output_folder import signals_end_the_block

    with signals_end_the_block():  # SIGTERM, Ctrl-C: the temporary folder is removed
        if args.urdf is None:
            return _planar(parser, args.links if args.links is not None else 2,
                           args.q1_zero or "horizontal", args.out, models, args.quiet)
        return _urdf(parser, args, models)


def _fail(parser: argparse.ArgumentParser, err: Exception) -> int:
    """Report ``err`` as one line (``prog: error: ...``); the exit status 2."""
    print(f"{parser.prog}: error: {err}", file=sys.stderr)
    return 2


def _planar(parser, links: int, q1_zero: str, out: Path | None, models: Path | None,
            quiet: bool) -> int:
    from derive.codegen.artifacts import OutputFolderError, check_output_folder
    from derive.codegen.planar import write_model

    suffix = "" if q1_zero == "horizontal" else f"_{q1_zero}"
    out = out if out is not None else models / f"arm{links}{suffix}"
    start = time.perf_counter()
    report, close = _stage_bar(quiet)
    try:
        check_output_folder(out)  # before the derivation, and again at the swap
        manifest = write_model(links, out, q1_zero, progress=report)
    except OutputFolderError as err:
        return _fail(parser, err)
    finally:
        close()
    _report(manifest, out, time.perf_counter() - start)
    return 0


def _urdf(parser, args, models: Path | None) -> int:
    from derive.chain.urdf import UrdfError, read_urdf
    from derive.codegen.artifacts import OutputFolderError
    from derive.codegen.chain import write_urdf_model

    start = time.perf_counter()
    try:
        name = args.name
        if name is None and args.out is None:
            name = read_urdf(args.urdf).name
            if not NAME.fullmatch(name):
                raise UrdfError(f"{args.urdf}: robot name {name!r} is not a folder name; "
                                "give --name")
        out = args.out if args.out is not None else models / name
        manifest = write_urdf_model(args.urdf, out, base=args.base, tip=args.tip, name=name)
    except (UrdfError, OutputFolderError) as err:
        return _fail(parser, err)
    _report(manifest, out, time.perf_counter() - start)
    return 0


def _report(manifest: dict, out: Path, elapsed: float) -> None:
    count = len(manifest["functions"])
    print(f"derived {manifest['model']}: {manifest['links']} joints, {count} functions into "
          f"{out} in {elapsed:.2f} s")


if __name__ == "__main__":
    from armctl.base.command import run_command

    run_command(main)

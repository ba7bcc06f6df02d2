"""``python -m derive``: derive an arm and write its generated model folder.

``--links N`` derives the planar arm of N uniform rods (``generated/arm<N>``);
``--urdf FILE`` derives the serial chain of a URDF (``generated/<NAME>``, NAME
defaulting to the URDF's robot name); ``--committed`` derives every planar model committed
under ``generated/`` in one command (what ``make derive`` runs: one start-up, the shared
SymPy work done once, one worker process per core; :mod:`derive.codegen.batch`). In a
source checkout the default folder is its ``generated/``; an installed armctl needs
``--out`` (its models are read-only package data). Bad input exits with status 2 and one
line.
"""
from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from derive.planar.arm import DEFAULT_PARAMETERS, Q1_ZEROS

REPO = Path(__file__).resolve().parent.parent
#: Chains longer than this get an estimate of the work before it starts.
ESTIMATE_FROM = 12
#: Longest chain derived without --force.
MAX_JOINTS = 30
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
    parser.add_argument("--committed", action="store_true",
                        help="derive every planar model committed under generated/ (arm2, "
                             "arm3, arm2_hanging, arm2_upright: what `make derive` runs) in "
                             "one command, one worker process per core; --out is then the "
                             "folder that receives their folders (default generated/)")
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
    parser.add_argument("--strict", action="store_true",
                        help="with --urdf: refuse what is otherwise warned of (an element or "
                             "attribute URDF does not define, a moving joint without <limit>, a "
                             "moving link without <inertial>)")
    parser.add_argument("--force", action="store_true",
                        help="with --urdf: accept masses, inertias, lengths and axes beyond the "
                             "ranges of real arms (10^4 kg, 10^4 kg m^2, 100 m, axis length "
                             f"10^-3 to 10^3), and a chain of more than {MAX_JOINTS} joints")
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

    from armctl.base.interrupts import raise_if_interrupted
    from derive.codegen.planar import STAGES

    bar = tqdm(total=len(STAGES), unit="stage", file=sys.stderr, leave=False,
               disable=quiet or not sys.stderr.isatty())

    def report(stage: str) -> None:  # a stage has begun: the ones before it are done
        raise_if_interrupted()
        if stage in STAGES:
            bar.update(STAGES.index(stage) - bar.n)
        bar.set_description_str(stage)
    return report, bar.close


def main(argv=None, prog: str = "python -m derive") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    if args.committed:
        for flag in ("links", "q1_zero", "urdf", "base", "tip", "name"):
            if getattr(args, flag) is not None:
                parser.error(f"argument --{flag.replace('_', '-')}: not with --committed")
        for flag in ("strict", "force"):
            if getattr(args, flag):
                parser.error(f"argument --{flag}: not with --committed")
    elif args.urdf is None:
        for flag in ("base", "tip", "name"):
            if getattr(args, flag) is not None:
                parser.error(f"argument --{flag}: only with --urdf")
        for flag in ("strict", "force"):
            if getattr(args, flag):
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
    from armctl.base.command import one_line_warnings
    from armctl.base.output_folder import signals_end_the_block

    with signals_end_the_block(), one_line_warnings():  # SIGTERM, Ctrl-C: the temporary folder is removed
        if args.committed:
            return _committed(parser, args.out if args.out is not None else models,
                              args.quiet)
        if args.urdf is None:
            return _planar(parser, args.links if args.links is not None else 2,
                           args.q1_zero or "horizontal", args.out, models, args.quiet)
        return _urdf(parser, args, models)


def _fail(parser: argparse.ArgumentParser, err: Exception) -> int:
    """Report ``err`` as one line (``prog: error: ...``); the exit status 2."""
    print(f"{parser.prog}: error: {err}", file=sys.stderr)
    return 2


def _full(parser: argparse.ArgumentParser, err: OSError, out: Path) -> int:
    """One line for a full disk under ``--out`` (its temporary folder is gone); status 1."""
    from armctl.base.disk import full_message, is_full

    if not is_full(err):
        raise err
    print(f"{parser.prog}: error: {full_message(err, out)}; {out} is as it was",
          file=sys.stderr)
    return 1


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
    except OSError as err:
        return _full(parser, err, out)
    finally:
        close()
    _report(manifest, out, time.perf_counter() - start)
    return 0


def _committed(parser, root: Path, quiet: bool) -> int:
    """``--committed``: the models of :data:`derive.codegen.batch.COMMITTED` into ``root``;
    one line per model, in that order; the status of the first that failed, else 0."""
    from derive.codegen.artifacts import OutputFolderError, check_output_folder
    from derive.codegen.batch import COMMITTED, WorkerError, derive_models

    try:
        for name, _, _ in COMMITTED:
            check_output_folder(root / name)  # all of them before any derivation
    except OutputFolderError as err:
        return _fail(parser, err)
    bar = None

    def report(outcome) -> None:
        nonlocal bar
        if bar is None:  # after the workers are forked: no tqdm thread is copied into them
            from tqdm import tqdm

            bar = tqdm(total=len(COMMITTED), unit="model", file=sys.stderr, leave=False,
                       disable=quiet or not sys.stderr.isatty())
        bar.update(1)
        bar.set_description_str(outcome.name)
    try:
        outcomes = derive_models(COMMITTED, root, report=report)
    except WorkerError as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 1
    finally:
        if bar is not None:
            bar.close()
    status = 0
    for outcome in outcomes:
        if outcome.status:
            print(f"{parser.prog}: error: {outcome.message}", file=sys.stderr)
            status = status or outcome.status
        else:
            print(f"derived {outcome.name}: {outcome.links} joints, {outcome.functions} "
                  f"functions into {outcome.out} in {outcome.seconds:.2f} s")
    return status


def _urdf(parser, args, models: Path | None) -> int:
    from derive.chain.urdf import UrdfError, read_urdf
    from derive.codegen.artifacts import OutputFolderError
    from derive.codegen.chain import write_urdf_model
    from derive.codegen.forked import WorkerError, cores

    start = time.perf_counter()
    out = args.out
    try:
        name = args.name
        if name is None and args.out is None:
            name = read_urdf(args.urdf, force=args.force).name
            if not NAME.fullmatch(name):
                raise UrdfError(f"{args.urdf}: robot name {name!r} is not a folder name; "
                                "give --name")
        out = args.out if args.out is not None else models / name
        _check_size(args)
        manifest = write_urdf_model(args.urdf, out, base=args.base, tip=args.tip, name=name,
                                    strict=args.strict, force=args.force, jobs=cores())
    except (UrdfError, OutputFolderError) as err:
        return _fail(parser, err)
    except WorkerError as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 1
    except OSError as err:
        return _full(parser, err, out)
    _report(manifest, out, time.perf_counter() - start)
    return 0


def estimate(n: int) -> tuple[float, float, float]:
    """``(seconds, output bytes, peak memory bytes)`` to derive a chain of ``n`` joints:
    power laws through two measured chains (18 joints: 24 s, a 48 MB folder, 225 MB peak
    RSS, measured for this estimate; 50 joints: 806 s, 370 MB, 1.64 GB, as issue #25
    measured them); the folder and the memory grow as n^2, the time as n^3.5."""
    ratio = n / 18
    return 24.0 * ratio ** 3.5, 48e6 * ratio ** 2, 225e6 * ratio ** 2


def _check_size(args) -> None:
    """Before a long derivation: the chain's size and an estimate for one over
    :data:`ESTIMATE_FROM` joints; one over :data:`MAX_JOINTS` is a ``UrdfError`` without
    --force."""
    from armctl.base.disk import human_bytes
    from derive.chain.extract import extract_chain
    from derive.chain.urdf import UrdfError, read_urdf

    n = extract_chain(read_urdf(args.urdf, force=args.force), base=args.base, tip=args.tip).n
    if n <= ESTIMATE_FROM:
        return
    seconds, size, memory = estimate(n)
    about = (f"about {seconds / 60:.0f} min" if seconds >= 120 else f"about {seconds:.0f} s") \
        + f", {human_bytes(size)} of output and {human_bytes(memory)} of memory"
    if n > MAX_JOINTS and not args.force:
        raise UrdfError(f"{args.urdf}: the chain has {n} joints; derive takes at most "
                        f"{MAX_JOINTS} without --force (this one would need {about})")
    print(f"armctl: a chain of {n} joints: {about} (estimated)", file=sys.stderr, flush=True)


def _report(manifest: dict, out: Path, elapsed: float) -> None:
    count = len(manifest["functions"])
    print(f"derived {manifest['model']}: {manifest['links']} joints, {count} functions into "
          f"{out} in {elapsed:.2f} s")


if __name__ == "__main__":
    from armctl.base.command import run_command

    run_command(main)

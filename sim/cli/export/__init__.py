"""``armctl export``: a designed law as standalone C99, with its reference, harness and check.

Writes ``--out DIR/<prefix>.h`` and ``<prefix>.c`` (the engine's sampled-data controller for
the hardware profile: encoder, rate filter, law, its states advanced once per period, delay
line, torque limit; see ``docs/export.md``), ``harness.c`` and a ``Makefile``; with
``--check`` it builds and runs the harness and compares it with the engine's run of the same
law, model, profile and scenario (exit 1 unless bit for bit or within 1e-12 relative; a
``--float32`` export's differences are reported only). Every option is checked before any
work; bad input exits 2 with one line. (A package of its own, so that ``sim/cli`` keeps room
for a study's command under the architecture test's limit of modules per folder.)
"""
from __future__ import annotations

import json
from pathlib import Path

from armctl.base.argtypes import positive_float
from armctl.base.command import Parser, one_line_warnings
from armctl.base.output_folder import OutputFolder
from sim.cli.options import (
    add_options,
    cases_or_exit,
    hardware_profile,
    load_model_or_exit,
    readings_or_exit,
    typed_reading_flag,
)
from sim.controllers import names

__all__ = ["main"]

DESCRIPTION = ("Export a designed law as standalone C99 (no dynamic memory, no globals that "
               "change), with its reference, a harness against the generated plant and a "
               "Makefile; --check proves it equal to the engine's run.")


def _parser(prog: str) -> Parser:
    laws = names()
    parser = Parser(prog=prog, description=DESCRIPTION)
    add_options(parser, "model", "reading", "feedforward", "hardware", "scenario", "dt")
    parser.add_argument("--case", nargs=1, default=None, metavar="CASE",
                        help="the case whose start and reference the harness runs and the "
                             "reference C holds: I, II, III or a --scenario file's (default "
                             "the first)")
    parser.add_argument("--controller", required=True, choices=laws, metavar="NAME",
                        help=f"the law to export, from {', '.join(laws)}")
    parser.add_argument("--duration", type=positive_float("--duration"), default=1.0,
                        help="the harness's horizon in s (default 1; a --scenario file's "
                             "duration applies unless given)")
    parser.add_argument("--float32", action="store_true",
                        help="single precision (float) for microcontrollers; its agreement "
                             "with the double export is in docs/export.md")
    parser.add_argument("--prefix", default=None,
                        help="prefix of the C names and files (a C identifier; default: the "
                             "controller's name)")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR",
                        help="the folder to write (new, empty or armctl's own)")
    parser.add_argument("--check", action="store_true",
                        help="build and run the harness and compare it with the engine's run")
    parser.add_argument("--quiet", action="store_true",
                        help="print only the check's line (nothing without --check)")
    return parser


def main(argv=None, prog: str = "armctl export") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    from sim.export.check import check_export, tools_problem
    from sim.export.spec import ExportError, ExportSpec, prefix_problem

    prefix = args.prefix if args.prefix is not None else args.controller
    problem = prefix_problem(prefix)
    if problem:
        parser.error(f"argument --prefix: {problem}")
    model = load_model_or_exit(parser, args.model)
    (reading,) = readings_or_exit(parser, [args.reading], model, typed_reading_flag(argv))
    settings, scenarios, chosen = cases_or_exit(parser, args, argv, model)
    profile = (hardware_profile(parser, args.hardware, model.n, settings.dt)
               if args.hardware is not None else None)
    if scenarios is None:
        from sim.studies.common.cases import study_cases

        scenarios = study_cases(model)
    case = args.case[0] if args.case else chosen[0]
    try:
        spec = ExportSpec(model=model, controller=args.controller, profile=profile,
                          settings=settings, scenario=scenarios[case], prefix=prefix,
                          reading=reading.name, feedforward=args.feedforward,
                          single=args.float32)
    except ExportError as err:
        parser.error(f"argument {err.flag}: {err}")
    if args.check:
        problem = tools_problem()
        if problem:
            parser.error(f"argument --check: {problem}")
    from sim.export.write import write_atomic, write_export

    with one_line_warnings(), OutputFolder(parser, "--out", args.out, "armctl export") as out:
        try:
            export = write_export(spec, out)
        except ExportError as err:
            parser.error(f"argument {err.flag}: {err}")
        if not args.quiet:
            print(f"{spec.controller} on {model.name}, case {case}, period "
                  f"{export.functions.period:g} s, {spec.real}: "
                  f"{', '.join(p.name for p in export.files)} in {args.out}")
            print(f"state: sizeof({prefix}_state) = {export.state_bytes} bytes")
        code = 0
        if args.check:
            try:
                result = check_export(export, out)
            except RuntimeError as err:
                parser.error(f"argument --check: {err}")
            write_atomic(out / "check.json", json.dumps(
                {"controller": spec.controller, "model": model.name, "case": case,
                 "real": spec.real, **result.as_dict()}, indent=2) + "\n")
            note = (" (float32 against the double engine: its agreement is in docs/export.md)"
                    if spec.single else "")
            print(result.summary() + note)
            if not spec.single and not result.within_tolerance:
                code = 1
    return code
